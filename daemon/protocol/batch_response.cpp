#include "batch_response.hpp"

#include <algorithm>

#include "hgp/rollout_batch_response_t.hpp"
#include "wire.hpp"

namespace hgpd {
namespace {

constexpr size_t kFixedBytes = 8 + 3 * 8 + 2 + wire_string_bytes(kMaxMessageLength) + 8 +
                               wire_string_bytes(kMaxModelNameLength) + 2 * 8 + 4 + 1 + 4 + 4 + 1 +
                               4 + 4 + 4 + 4 + 5 * 4;
constexpr size_t kPerCandidateBytes = 8 + 8 + 4;

}  // namespace

int64_t batch_response_fingerprint() { return hgp::rollout_batch_response_t::getHash(); }

size_t batch_reply_bytes(size_t candidates, size_t steps, size_t n_x, size_t n_modes, int32_t mode, bool per_step) {
  size_t bytes = kFixedBytes + candidates * kPerCandidateBytes;
  if (mode == kReplyCost) bytes += candidates * 16 + (per_step ? candidates * steps * 16 : 0);
  if (mode == kReplyMoments) bytes += candidates * steps * 8 * (n_x + n_x * (n_x + 1) / 2 + n_modes);
  return bytes;
}

size_t encode_batch_response(const BatchReplyHeader& header, int32_t answered, const hgp_batch_stats* stats,
                             const hgp_cost_summary* costs, const hgp_moments* moments, uint8_t* buffer,
                             size_t capacity) {
  const ResponseHeader& h = header.base;
  if (!stats) answered = 0;
  WireWriter out(buffer, capacity);
  write_response_preamble(&out, batch_response_fingerprint(), h);
  out.i8(int8_t(header.variance_at_centre));
  out.i32(h.max_components);
  out.i32(header.paced_from_step);
  out.i8(int8_t(header.reply_mode));
  out.i32(header.horizon);
  out.i32(answered);
  for (int32_t c = 0; c < answered; ++c) out.f64(stats[c].rollout.mass_pruned);
  for (int32_t c = 0; c < answered; ++c) out.f64(stats[c].rollout.mass_not_in_table);
  for (int32_t c = 0; c < answered; ++c) out.i32(stats[c].initial_mode_used);

  const int32_t n_cost = header.reply_mode == kReplyCost && costs ? answered : 0;
  const int32_t cost_steps = n_cost > 0 && header.cost_per_step ? header.horizon + 1 : 0;
  out.i32(n_cost);
  for (int32_t c = 0; c < n_cost; ++c) out.f64(costs[c].total_mean);
  for (int32_t c = 0; c < n_cost; ++c) out.f64(costs[c].total_sd);
  out.i32(cost_steps);
  for (int32_t c = 0; c < n_cost; ++c)
    for (int32_t t = 0; t < cost_steps; ++t) out.f64(costs[c].step_mean[t]);
  for (int32_t c = 0; c < n_cost; ++c)
    for (int32_t t = 0; t < cost_steps; ++t) out.f64(costs[c].step_sd[t]);

  const int32_t n_moments = header.reply_mode == kReplyMoments && moments ? answered : 0;
  const int32_t steps = n_moments > 0 ? header.horizon + 1 : 0;
  const int32_t n = n_moments > 0 ? moments[0].n_x : 0, modes = n_moments > 0 ? moments[0].n_modes : 0;
  out.i32(n_moments);
  out.i32(steps);
  out.i32(n);
  out.i32(n * (n + 1) / 2);
  out.i32(modes);
  for (int32_t c = 0; c < n_moments; ++c)
    for (int32_t t = 0; t < steps; ++t)
      for (int32_t i = 0; i < n; ++i) out.f64(moments[c].mean[size_t(t) * n + i]);
  for (int32_t c = 0; c < n_moments; ++c)
    for (int32_t t = 0; t < steps; ++t)
      for (int32_t i = 0; i < n; ++i)
        for (int32_t j = i; j < n; ++j) out.f64(moments[c].cov[(size_t(t) * n + i) * n + j]);
  for (int32_t c = 0; c < n_moments; ++c)
    for (int32_t t = 0; t < steps; ++t)
      for (int32_t j = 0; j < modes; ++j) out.f64(moments[c].mode_prob[size_t(t) * modes + j]);
  return out.failed() ? 0 : out.size();
}

namespace {

bool fail(std::string* error, const char* what) {
  *error = what;
  return false;
}

}  // namespace

bool read_batch_response(const uint8_t* data, size_t size, BatchResponse* out, std::string* error) {
  WireReader in(data, size);
  if (in.i64() != batch_response_fingerprint()) return fail(error, "not a rollout_batch_response_t");
  *out = BatchResponse();
  in.i64();  // utime
  out->request_id = in.i64();
  out->sequence = in.i64();
  out->status = ResponseStatus(in.i16());
  const char* chars = nullptr;
  size_t length = 0;
  if (!in.string(kMaxMessageLength, &chars, &length)) return fail(error, "message unreadable");
  out->message.assign(chars, length);
  out->model_checksum = in.i64();
  if (!in.string(kMaxModelNameLength, &chars, &length)) return fail(error, "model name unreadable");
  out->model_name.assign(chars, length);
  out->queue_us = in.i64();
  out->compute_us = in.i64();
  out->mc_samples = in.i32();
  out->variance_at_centre = in.i8();
  out->max_components = in.i32();
  out->paced_from_step = in.i32();
  out->reply_mode = in.i8();
  out->horizon = in.i32();
  out->n_candidates = in.i32();
  if (in.failed() || out->n_candidates < 0) return fail(error, "header truncated");
  const uint64_t n = uint64_t(out->n_candidates);
  // Each array: check the bytes are there, then read them.
  auto doubles = [&](uint64_t count, std::vector<double>* v) {
    if (count > in.remaining() / 8) return false;
    v->resize(size_t(count));
    for (double& x : *v) x = in.f64();
    return !in.failed();
  };
  if (!doubles(n, &out->mass_pruned) || !doubles(n, &out->mass_not_in_table))
    return fail(error, "masses truncated");
  if (n > in.remaining() / 4) return fail(error, "initial modes truncated");
  out->initial_mode.resize(size_t(n));
  for (int32_t& m : out->initial_mode) m = in.i32();
  const int32_t n_cost = in.i32();
  if (in.failed() || n_cost < 0) return fail(error, "cost count unreadable");
  if (!doubles(uint64_t(n_cost), &out->cost_mean) || !doubles(uint64_t(n_cost), &out->cost_sd))
    return fail(error, "costs truncated");
  out->n_cost_steps = in.i32();
  if (in.failed() || out->n_cost_steps < 0) return fail(error, "cost steps unreadable");
  const uint64_t step_costs = uint64_t(n_cost) * uint64_t(out->n_cost_steps);
  if (!doubles(step_costs, &out->step_cost_mean) || !doubles(step_costs, &out->step_cost_sd))
    return fail(error, "step costs truncated");
  const int32_t n_moments = in.i32();
  out->n_steps = in.i32();
  out->n_x = in.i32();
  const int32_t n_cov = in.i32();
  out->n_modes = in.i32();
  if (in.failed() || n_moments < 0 || out->n_steps < 0 || out->n_x < 0 || out->n_modes < 0 ||
      n_cov != out->n_x * (out->n_x + 1) / 2)
    return fail(error, "moment counts unreadable");
  const uint64_t cells = uint64_t(n_moments) * uint64_t(out->n_steps);
  std::vector<double> packed;
  if (!doubles(cells * uint64_t(out->n_x), &out->mean) || !doubles(cells * uint64_t(n_cov), &packed) ||
      !doubles(cells * uint64_t(out->n_modes), &out->mode_prob))
    return fail(error, "moments truncated");
  const size_t nx = size_t(out->n_x);
  out->cov.assign(size_t(cells) * nx * nx, 0.0);
  for (size_t cell = 0; cell < size_t(cells); ++cell) {
    size_t p = cell * size_t(n_cov);
    for (size_t i = 0; i < nx; ++i)
      for (size_t j = i; j < nx; ++j, ++p)
        out->cov[(cell * nx + i) * nx + j] = out->cov[(cell * nx + j) * nx + i] = packed[p];
  }
  if (in.remaining() != 0) return fail(error, "bytes after the last field");
  return true;
}

}  // namespace hgpd
