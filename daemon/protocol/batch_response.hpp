// batch_response.hpp - writes a hgp.rollout_batch_response_t from the runtime's cost
// summaries or moments into a buffer sized once at start, and reads one back (clients,
// tests, hgp-bench). Sized to the reply mode: totals of a cost reply are 4 doubles and an
// int per candidate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hgp/hgp.h"
#include "response_encoder.hpp"

namespace hgpd {

constexpr int32_t kMaxCandidates = 64;  // candidates of one batch request

// The batch request's reply modes and cost kinds (rollout_batch_request_t's constants).
constexpr int32_t kReplyMoments = 1, kReplyCost = 2;

// What served the batch and what each candidate's rollout reported.
struct BatchReplyHeader {
  ResponseHeader base;            // ids, status, message, model, times
  int32_t variance_at_centre = 0;
  int32_t paced_from_step = 0;
  int32_t reply_mode = 0;
  int32_t horizon = 0;
  bool cost_per_step = false;
};

// Bytes of a batch reply: `candidates` in reply_mode over `steps` (horizon + 1) steps; without
// candidates (refusals) the fixed part.
size_t batch_reply_bytes(size_t candidates, size_t steps, size_t n_x, size_t n_modes, int32_t reply_mode,
                         bool cost_per_step);

// Encodes the first `answered` candidates (costs or moments per reply_mode; both may be
// NULL for a refusal, answered 0). Returns the bytes written, 0 if capacity is too small.
size_t encode_batch_response(const BatchReplyHeader& header, int32_t answered,
                             const hgp_batch_stats* stats, const hgp_cost_summary* costs,
                             const hgp_moments* moments, uint8_t* buffer, size_t capacity);

int64_t batch_response_fingerprint();

struct BatchResponse {
  int64_t request_id = 0, sequence = 0;
  ResponseStatus status = ResponseStatus::kOk;
  std::string message, model_name;
  int64_t model_checksum = 0, queue_us = 0, compute_us = 0;
  int32_t mc_samples = 0, variance_at_centre = 0, max_components = 0, paced_from_step = 0;
  int32_t reply_mode = 0, horizon = 0, n_candidates = 0;
  std::vector<double> mass_pruned, mass_not_in_table;  // (n_candidates)
  std::vector<int32_t> initial_mode;                   // (n_candidates)
  std::vector<double> cost_mean, cost_sd;              // (n_candidates) with REPLY_COST
  int32_t n_cost_steps = 0;
  std::vector<double> step_cost_mean, step_cost_sd;    // (n_candidates x n_cost_steps)
  int32_t n_steps = 0, n_x = 0, n_modes = 0;
  std::vector<double> mean, cov, mode_prob;            // (n_candidates x n_steps x n_x / n_x^2 full / n_modes)
};

// False with a one-line *error for a malformed message; counts are checked against the
// bytes left before anything is allocated.
bool read_batch_response(const uint8_t* data, size_t size, BatchResponse* out, std::string* error);

}  // namespace hgpd
