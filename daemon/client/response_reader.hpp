// response_reader.hpp - reads a hgp.rollout_response_t from raw bytes for clients and
// tests, checking every count against the bytes left before it allocates, and expands the
// packed covariances back to full (n_x x n_x) row-major matrices.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "response_encoder.hpp"

namespace hgpd {

struct RolloutResponse {
  int64_t utime = 0;
  int64_t request_id = 0;
  int64_t sequence = 0;
  ResponseStatus status = ResponseStatus::kOk;
  std::string message;
  int64_t model_checksum = 0;
  std::string model_name;
  int64_t queue_us = 0, compute_us = 0;
  int64_t arrived_ns = 0;  // CLOCK_MONOTONIC when RolloutClient had it decoded (not on the wire)
  int32_t mc_samples = 0, max_components = 0;
  double mass_pruned = 0, mass_not_in_table = 0;
  int64_t daemon_id = 0;  // the hgpd that answered
  int32_t n_x = 0;
  std::vector<int32_t> n_components;  // (n_steps)
  std::vector<int32_t> mode;          // (n_total), step 0's components first
  std::vector<double> weight;         // (n_total)
  std::vector<double> mean;           // (n_total x n_x)
  std::vector<double> cov;            // (n_total x n_x x n_x), full, row-major
  int32_t n_steps() const { return int32_t(n_components.size()); }
};

// False with a one-line *error for a malformed message.
bool read_response(const uint8_t* data, size_t size, RolloutResponse* out, std::string* error);

// Reads just the request id (false if the message is not a response).
bool peek_response_id(const uint8_t* data, size_t size, int64_t* request_id);

}  // namespace hgpd
