// response_encoder.hpp - writes a hgp.rollout_response_t straight from a runtime result
// into a buffer sized once at start (the generated encode needs std::vectors, i.e.
// allocation per reply). Covariances go out as their upper triangle.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hgp/hgp.h"

namespace hgpd {

// Response status codes (hgp.rollout_response_t's STATUS_* constants).
enum class ResponseStatus : int16_t {
  kOk = 0,
  kDegraded = 1,
  kDeadlineTruncated = 2,
  kBadRequest = 3,
  kModelMismatch = 4,
  kOverloaded = 5,
  kInternalError = 6,
};
const char* response_status_name(ResponseStatus status);

struct ResponseHeader {
  int64_t request_id = 0;
  int64_t sequence = 0;
  ResponseStatus status = ResponseStatus::kOk;
  const char* message = "";
  int64_t model_checksum = 0;
  const char* model_name = "";
  int64_t queue_us = 0;
  int64_t compute_us = 0;
  int32_t mc_samples = 0;
  int32_t max_components = 0;
  double mass_pruned = 0;        // hgp_rollout_stats' two masses
  double mass_not_in_table = 0;
  int64_t daemon_id = 0;         // the answering hgpd (group_membership.hpp)
};

constexpr size_t kMaxMessageLength = 255;     // longer messages are cut
constexpr size_t kMaxModelNameLength = 63;

class WireWriter;  // wire.hpp

// The fields both reply types begin with, fingerprint first (the send time is taken now).
void write_response_preamble(WireWriter* out, int64_t fingerprint, const ResponseHeader& h);

// Bytes of the largest response: steps = max_horizon + 1, every step at max_components.
size_t max_response_bytes(int32_t n_x, int32_t max_horizon, int32_t max_components);

// Encodes header + mixture (result may be NULL: no mixture, n_x = 0). Returns the bytes
// written, 0 if `capacity` is too small. Allocates nothing.
size_t encode_response(const ResponseHeader& header, const hgp_rollout_result* result,
                       uint8_t* buffer, size_t capacity);

// The fingerprint hgp.rollout_response_t has on the wire.
int64_t response_fingerprint();

}  // namespace hgpd
