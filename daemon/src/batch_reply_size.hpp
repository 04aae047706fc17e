// batch_reply_size.hpp - how large the batch replies of hgpd's limits and requests are: the
// validator refuses a request whose reply would not fit, a worker sizes its buffer once.
#pragma once

#include <cstddef>
#include <cstdint>

#include "batch_response.hpp"
#include "request_validator.hpp"

namespace hgpd {

// Bytes of the reply the validated batch `view` asks for, for a model with n_modes.
size_t batch_response_bytes(const RequestView& view, int32_t n_modes);
// The largest batch reply a worker's buffer holds: a cost reply with per-step costs of
// kMaxCandidates at --max-horizon, or a single full reply, whichever is larger.
size_t batch_reply_capacity(const RequestLimits& limits);
// Candidates a moments reply may carry: as many as fit that buffer at --max-horizon (a
// worker holds their moments).
int32_t max_moment_candidates(const RequestLimits& limits);

}  // namespace hgpd
