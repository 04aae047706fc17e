// request_validator.hpp - structural check of a raw hgp.rollout_request_t (or
// hgp.rollout_batch_request_t, version 2 or 1, told apart by the fingerprint) before
// anything is decoded or allocated: the 8-byte fingerprint, every count against the
// daemon's limits and against the bytes left, the exact message length. Produces a
// view of byte offsets into the message; the generated decode() is never run on
// untrusted bytes (it resizes vectors to whatever count the wire says).
#pragma once

#include <cstddef>
#include <cstdio>
#include <cstdint>

#include "batch_response.hpp"  // kMaxCandidates and the reply modes
#include "channels.hpp"
#include "propagation.hpp"
#include "reject_reason.hpp"

namespace hgpd {

// What the serving model and the daemon's flags allow.
struct RequestLimits {
  int32_t n_x = 0;             // model state dimension
  int32_t n_u = 0;             // model action dimension
  int32_t n_modes = 0;         // model modes (initial_mode must be -2, -1 or below this)
  int32_t max_horizon = 0;     // --max-horizon
  int32_t max_components = 0;  // --max-components
  int32_t max_mc_samples = 0;  // --mc-samples
};

// The largest policy_steps: a policy may hold one entry per state x_0..x_H, as hgp-plan
// writes it; the runtime reads entries 0..horizon-1 (hgp_policy.n_steps >= horizon).
inline int32_t max_policy_steps(const RequestLimits& limits) { return limits.max_horizon + 1; }

constexpr size_t kMaxBatchRequestBytes = size_t(1) << 20;  // a queue slot holds one

// Largest well-formed rollout_request_t for these limits, bytes: one larger is refused
// as oversized.
size_t max_request_bytes(const RequestLimits& limits);
// Largest message of either type hgpd reads (the size of a queue slot and of the
// receiver's reassembly): a batch request may be larger, up to kMaxBatchRequestBytes.
size_t max_queued_request_bytes(const RequestLimits& limits);
// True when the message starts with rollout_batch_request_t's fingerprint or version 1's.
bool is_batch_request(const uint8_t* data, size_t size);

// Scalars of a request and the byte offsets of its arrays (big-endian doubles), valid
// for the buffer that was validated or any copy of it.
struct RequestView {
  int64_t utime = 0;
  int64_t request_id = 0;
  size_t reply_channel_offset = 0;  // NUL-terminated in the buffer
  size_t reply_channel_length = 0;
  int32_t n_x = 0, n_u = 0, horizon = 0, initial_mode = -1, policy_steps = 0, n_u_bounds = 0;
  int32_t mc_samples = 0, max_components = 0, deadline_us = 0;
  int64_t seed = 0;
  double ut_alpha = 0, ut_beta = 0, ut_kappa = 0;
  size_t x0_mean_offset = 0;  // (n_x)
  size_t x0_cov_offset = 0;   // (n_x x n_x)
  size_t K_offset = 0;        // (policy_steps x n_u x n_x)
  size_t k_offset = 0;        // (policy_steps x n_u)
  size_t S_offset = 0;        // (policy_steps x n_u x n_u)
  size_t u_min_offset = 0;    // (n_u_bounds)
  size_t u_max_offset = 0;    // (n_u_bounds)
  // A rollout_batch_request_t: K and k then hold n_candidates policies each.
  bool batch = false;
  int32_t n_candidates = 1, gain_steps = 0, reply_mode = 0, cost_kind = 0, n_targets = 0, n_u_target = 0,
          n_u_weight = 0;
  int32_t propagation = HGP_PROPAGATE_UNSCENTED;  // hgp_propagation; version 1: the UT
  bool exact = false, cost_per_step = false;
  size_t x_target_offset = 0;  // (n_targets x n_x)
  size_t x_weight_offset = 0;  // (n_x x n_x)
  size_t u_target_offset = 0;  // (n_targets x n_u_target)
  size_t u_weight_offset = 0;  // (n_u_weight x n_u_weight)
};

// The outcome; `answerable` says the id and reply channel were read and can be used to
// send the refusal back (view->request_id and the reply channel are then set).
struct Validation {
  RejectReason reason = RejectReason::kNone;
  bool answerable = false;
  char message[192] = {0};
  bool ok() const { return reason == RejectReason::kNone; }
};

// Records the reason and a printf-formatted message in *result; returns false (the caller's
// "refused").
template <typename... Args>
bool reject(Validation* result, RejectReason reason, const char* format, Args... args) {
  result->reason = reason;
  std::snprintf(result->message, sizeof(result->message), format, args...);
  return false;
}

// Checks `data` (size bytes) and fills *view. Allocates nothing.
void validate_request(const uint8_t* data, size_t size, const RequestLimits& limits,
                      RequestView* view, Validation* result);

// The fingerprint hgp.rollout_request_t has on the wire (big-endian first 8 bytes).
int64_t request_fingerprint();
// The same for hgp.rollout_batch_request_t.
int64_t batch_request_fingerprint();
// Version 1 of the batch request (hgp.rollout_batch_request_v1_t), still served.
int64_t batch_request_v1_fingerprint();

}  // namespace hgpd
