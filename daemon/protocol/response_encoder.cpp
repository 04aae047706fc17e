#include "response_encoder.hpp"

#include <chrono>
#include <cstring>

#include "hgp/rollout_response_t.hpp"
#include "wire.hpp"

namespace hgpd {
namespace {

int64_t unix_time_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

size_t bounded_length(const char* s, size_t max_length) {
  size_t n = 0;
  while (s && n < max_length && s[n]) ++n;
  return n;
}

}  // namespace

void write_response_preamble(WireWriter* out, int64_t fingerprint, const ResponseHeader& h) {
  out->i64(fingerprint);
  out->i64(unix_time_us());
  out->i64(h.request_id);
  out->i64(h.sequence);
  out->i16(int16_t(h.status));
  out->string(h.message, bounded_length(h.message, kMaxMessageLength));
  out->i64(h.model_checksum);
  out->string(h.model_name, bounded_length(h.model_name, kMaxModelNameLength));
  out->i64(h.queue_us);
  out->i64(h.compute_us);
  out->i32(h.mc_samples);
}

const char* response_status_name(ResponseStatus status) {
  switch (status) {
    case ResponseStatus::kOk: return "ok";
    case ResponseStatus::kDegraded: return "degraded";
    case ResponseStatus::kDeadlineTruncated: return "deadline truncated";
    case ResponseStatus::kBadRequest: return "bad request";
    case ResponseStatus::kModelMismatch: return "model mismatch";
    case ResponseStatus::kOverloaded: return "overloaded";
    case ResponseStatus::kInternalError: return "internal error";
  }
  return "unknown";
}

int64_t response_fingerprint() { return hgp::rollout_response_t::getHash(); }

size_t max_response_bytes(int32_t n_x, int32_t max_horizon, int32_t max_components) {
  const size_t n = size_t(n_x), steps = size_t(max_horizon) + 1;
  const size_t total = steps * size_t(max_components);
  const size_t fixed = 8 + 3 * 8 + 2 + wire_string_bytes(kMaxMessageLength) + 8 +
                       wire_string_bytes(kMaxModelNameLength) + 2 * 8 + 2 * 4 + 2 * 8 + 3 * 4 + 4 + 8;
  return fixed + 4 * steps + total * (4 + 8 + 8 * n + 8 * (n * (n + 1) / 2));
}

size_t encode_response(const ResponseHeader& h, const hgp_rollout_result* result,
                       uint8_t* buffer, size_t capacity) {
  WireWriter out(buffer, capacity);
  write_response_preamble(&out, response_fingerprint(), h);
  out.i32(h.max_components);
  out.f64(h.mass_pruned);
  out.f64(h.mass_not_in_table);

  const int32_t n = result ? result->n_x : 0;
  const int32_t steps = result ? result->steps_written : 0;
  const int32_t stride = result ? result->capacity_segments : 0;
  int32_t total = 0;
  for (int32_t t = 0; t < steps; ++t) total += result->n_components[t];
  out.i32(n);
  out.i32(steps);
  out.i32(total);
  for (int32_t t = 0; t < steps; ++t) out.i32(result->n_components[t]);
  // Component c of step t sits at t * stride + c in the result.
  for (int32_t t = 0; t < steps; ++t)
    for (int32_t c = 0; c < result->n_components[t]; ++c) out.i32(result->mode[t * stride + c]);
  for (int32_t t = 0; t < steps; ++t)
    for (int32_t c = 0; c < result->n_components[t]; ++c)
      out.f64(result->weight[t * stride + c]);
  for (int32_t t = 0; t < steps; ++t)
    for (int32_t c = 0; c < result->n_components[t]; ++c) {
      const double* mean = result->mean + (size_t(t) * stride + c) * n;
      for (int32_t i = 0; i < n; ++i) out.f64(mean[i]);
    }
  out.i32(n * (n + 1) / 2);
  for (int32_t t = 0; t < steps; ++t)
    for (int32_t c = 0; c < result->n_components[t]; ++c) {
      const double* cov = result->cov + (size_t(t) * stride + c) * n * n;
      for (int32_t i = 0; i < n; ++i)
        for (int32_t j = i; j < n; ++j) out.f64(cov[i * n + j]);
    }
  out.i64(h.daemon_id);
  return out.failed() ? 0 : out.size();
}

}  // namespace hgpd
