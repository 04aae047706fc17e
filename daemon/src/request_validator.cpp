#include "request_validator.hpp"

#include <algorithm>
#include <cstdio>

#include "channels.hpp"
#include "batch_reply_size.hpp"
#include "hgp/rollout_batch_request_t.hpp"
#include "hgp/rollout_batch_request_v1_t.hpp"
#include "hgp/rollout_request_t.hpp"
#include "wire.hpp"

namespace hgpd {
namespace {

// Reads the id and reply channel that every answer needs.
bool read_header(WireReader* in, const uint8_t* data, RequestView* view, Validation* result) {
  view->utime = in->i64();
  view->request_id = in->i64();
  const char* channel = nullptr;
  size_t length = 0;
  if (!in->string(kMaxChannelLength, &channel, &length) || !is_valid_channel_name(channel, length))
    return reject(result, RejectReason::kBadHeader,
                  "request id or reply channel unreadable (channel must be 1..63 printable bytes)");
  if (is_reserved_channel(channel, length))
    return reject(result, RejectReason::kReservedChannel,
                  "reply channel %.*s is one of hgp's own channels", int(length), channel);
  view->reply_channel_offset = size_t(reinterpret_cast<const uint8_t*>(channel) - data);
  view->reply_channel_length = length;
  result->answerable = true;
  return true;
}

bool read_array(WireReader* in, uint64_t count, size_t* offset, const char* name,
                Validation* result) {
  if (!in->array(count, 8, offset))
    return reject(result, RejectReason::kTruncated, "message ends inside %s (%llu values)", name,
                  static_cast<unsigned long long>(count));
  return true;
}

bool in_range(int32_t value, int32_t low, int32_t high) { return value >= low && value <= high; }

// n_x, n_u and horizon against the model and the limits, then p(x0)'s arrays: the start of
// both request types.
bool read_sizes_and_x0(WireReader* in, const RequestLimits& limits, RequestView* view, Validation* result) {
  view->n_x = in->i32();
  view->n_u = in->i32();
  view->horizon = in->i32();
  if (in->failed()) return reject(result, RejectReason::kTruncated, "message ends in its sizes");
  if (view->n_x != limits.n_x || view->n_u != limits.n_u)
    return reject(result, RejectReason::kDimensionMismatch,
                  "request has n_x = %d, n_u = %d; the model has n_x = %d, n_u = %d", view->n_x,
                  view->n_u, limits.n_x, limits.n_u);
  if (!in_range(view->horizon, 1, limits.max_horizon))
    return reject(result, RejectReason::kHorizon, "horizon %d outside 1..%d (--max-horizon)",
                  view->horizon, limits.max_horizon);
  const uint64_t n_x = uint64_t(view->n_x);
  return read_array(in, n_x, &view->x0_mean_offset, "x0_mean", result) &&
         read_array(in, n_x * n_x, &view->x0_cov_offset, "x0_cov", result);
}

// Samples, component cap and deadline of either request type against the daemon's limits.
bool check_options(const RequestView& view, const RequestLimits& limits, Validation* result) {
  if (!in_range(view.mc_samples, 0, limits.max_mc_samples))
    return reject(result, RejectReason::kCountOverLimit, "mc_samples %d outside 0..%d (--mc-samples)",
                  view.mc_samples, limits.max_mc_samples);
  if (!in_range(view.max_components, 0, limits.max_components))
    return reject(result, RejectReason::kCountOverLimit,
                  "max_components %d outside 0..%d (--max-components)", view.max_components,
                  limits.max_components);
  if (view.deadline_us < 0)
    return reject(result, RejectReason::kBadValue, "deadline_us %d is negative", view.deadline_us);
  return true;
}

// -2: the runtime takes the mode from the guard at the initial mean (hgp.h).
bool check_initial_mode(const RequestView& view, const RequestLimits& limits, Validation* result) {
  if (in_range(view.initial_mode, -2, limits.n_modes - 1)) return true;
  return reject(result, RejectReason::kDimensionMismatch, "initial_mode %d outside -2..%d (the model's modes)",
                view.initial_mode, limits.n_modes - 1);
}

// policy_steps: 1 (time-invariant) or one per step, at least the horizon.
bool check_policy_steps(const RequestView& view, const RequestLimits& limits, Validation* result) {
  const int32_t most = max_policy_steps(limits);
  if (view.policy_steps == 1 || in_range(view.policy_steps, view.horizon, most)) return true;
  return reject(result, RejectReason::kCountOverLimit,
                "policy_steps %d must be 1 or in horizon..max-horizon + 1 (%d..%d)", view.policy_steps,
                view.horizon, most);
}

// n_u_bounds (0, or n_u) and the u_min, u_max arrays.
bool read_bounds(WireReader* in, RequestView* view, Validation* result) {
  view->n_u_bounds = in->i32();
  if (in->failed()) return reject(result, RejectReason::kTruncated, "message ends before bounds");
  if (view->n_u_bounds != 0 && view->n_u_bounds != view->n_u)
    return reject(result, RejectReason::kCountOverLimit, "n_u_bounds %d must be 0 or n_u = %d",
                  view->n_u_bounds, view->n_u);
  return read_array(in, uint64_t(view->n_u_bounds), &view->u_min_offset, "u_min", result) &&
         read_array(in, uint64_t(view->n_u_bounds), &view->u_max_offset, "u_max", result);
}

// The options both request types carry after the bounds, in this order (checked by
// check_options once the caller has seen that the message did not end in them).
void read_rollout_options(WireReader* in, RequestView* view) {
  view->mc_samples = in->i32();
  view->max_components = in->i32();
  view->deadline_us = in->i32();
  view->seed = in->i64();
  view->ut_alpha = in->f64();
  view->ut_beta = in->f64();
  view->ut_kappa = in->f64();
}

bool validate_batch(WireReader& in, const uint8_t* data, size_t size, const RequestLimits& limits,
                    int32_t layout_version, RequestView* view, Validation* result);

bool validate(const uint8_t* data, size_t size, const RequestLimits& limits, RequestView* view,
              Validation* result) {
  if (size < 8)
    return reject(result, RejectReason::kTooShort, "message of %zu bytes has no fingerprint",
                  size);
  WireReader in(data, size);
  const int64_t fingerprint = in.i64();
  if (fingerprint == batch_request_fingerprint()) return validate_batch(in, data, size, limits, 2, view, result);
  if (fingerprint == batch_request_v1_fingerprint())
    return validate_batch(in, data, size, limits, 1, view, result);
  if (fingerprint != request_fingerprint()) {
    // Perhaps a client built with another version of the type: answer it if the header
    // still reads, so its user learns why; otherwise it is only counted.
    Validation header;
    if (read_header(&in, data, view, &header)) result->answerable = true;
    return reject(result, RejectReason::kFingerprint,
                  "fingerprint %016llx is not hgp.rollout_request_t (%016llx): rebuild the "
                  "client with the current lcm_types",
                  static_cast<unsigned long long>(fingerprint),
                  static_cast<unsigned long long>(request_fingerprint()));
  }
  if (!read_header(&in, data, view, result)) return false;

  if (!read_sizes_and_x0(&in, limits, view, result)) return false;
  const uint64_t n_x = uint64_t(view->n_x), n_u = uint64_t(view->n_u);

  view->initial_mode = in.i32();
  view->policy_steps = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends before policy");
  if (!check_initial_mode(*view, limits, result)) return false;
  if (!check_policy_steps(*view, limits, result)) return false;
  const uint64_t steps = uint64_t(view->policy_steps);
  if (!read_array(&in, steps * n_u * n_x, &view->K_offset, "policy K", result)) return false;
  if (!read_array(&in, steps * n_u, &view->k_offset, "policy k", result)) return false;
  if (!read_array(&in, steps * n_u * n_u, &view->S_offset, "policy S", result)) return false;

  if (!read_bounds(&in, view, result)) return false;

  read_rollout_options(&in, view);
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends in its options");
  if (!check_options(*view, limits, result)) return false;
  if (in.remaining() != 0)
    return reject(result, RejectReason::kTrailingBytes, "%zu bytes after the last field",
                  in.remaining());
  return true;
}

// The batch request after its fingerprint (rollout_batch_request_t.lcm, or version 1's
// layout without the propagation, rollout_batch_request_v1_t.lcm): the same checks as the
// single request's, for the candidates, the reply mode and the cost, and a reply that fits
// the worker's buffer.
bool validate_batch(WireReader& in, const uint8_t* data, size_t size, const RequestLimits& limits,
                    int32_t layout_version, RequestView* view, Validation* result) {
  view->batch = true;
  if (!read_header(&in, data, view, result)) return false;
  if (size > kMaxBatchRequestBytes)
    return reject(result, RejectReason::kOversized, "batch request of %zu bytes exceeds %zu", size,
                  kMaxBatchRequestBytes);
  const int32_t version = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends in its sizes");
  if (version != layout_version)
    return reject(result, RejectReason::kBadValue,
                  "batch request version %d in the layout of version %d (its fingerprint); this hgpd reads 1 and 2",
                  version, layout_version);
  if (!read_sizes_and_x0(&in, limits, view, result)) return false;
  const uint64_t n_x = uint64_t(view->n_x), n_u = uint64_t(view->n_u);
  view->initial_mode = in.i32();
  view->n_candidates = in.i32();
  view->policy_steps = in.i32();
  view->gain_steps = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends before policy");
  if (!check_initial_mode(*view, limits, result)) return false;
  if (!in_range(view->n_candidates, 1, kMaxCandidates))
    return reject(result, RejectReason::kCountOverLimit, "n_candidates %d outside 1..%d",
                  view->n_candidates, kMaxCandidates);
  if (!check_policy_steps(*view, limits, result)) return false;
  if (view->gain_steps != 1 && view->gain_steps != view->policy_steps)
    return reject(result, RejectReason::kCountOverLimit, "gain_steps %d must be 1 or policy_steps = %d",
                  view->gain_steps, view->policy_steps);
  const uint64_t steps = uint64_t(view->policy_steps), candidates = uint64_t(view->n_candidates);
  const uint64_t gains = uint64_t(view->gain_steps);
  if (!read_array(&in, candidates * gains * n_u * n_x, &view->K_offset, "policy K", result)) return false;
  if (!read_array(&in, candidates * steps * n_u, &view->k_offset, "policy k", result)) return false;
  if (!read_array(&in, steps * n_u * n_u, &view->S_offset, "policy S", result)) return false;
  if (!read_bounds(&in, view, result)) return false;
  read_rollout_options(&in, view);
  const int8_t propagation = layout_version >= 2 ? in.i8() : int8_t(HGP_PROPAGATE_UNSCENTED);
  const int8_t exact = in.i8();
  view->reply_mode = in.i8();
  view->cost_kind = in.i8();
  const int8_t per_step = in.i8();
  view->n_targets = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends in its options");
  if (!check_options(*view, limits, result)) return false;
  if (!is_propagation(propagation))
    return reject(result, RejectReason::kBadValue,
                  "propagation %d is not UNSCENTED (0), CENTRE_VARIANCE (1) or LINEARISED (2)", propagation);
  view->propagation = propagation;
  if (exact != 0 && exact != 1) return reject(result, RejectReason::kBadValue, "exact %d is not 0 or 1", exact);
  if (per_step != 0 && per_step != 1)
    return reject(result, RejectReason::kBadValue, "cost_per_step %d is not 0 or 1", per_step);
  view->exact = exact == 1;
  view->cost_per_step = per_step == 1;
  if (view->reply_mode != kReplyMoments && view->reply_mode != kReplyCost)
    return reject(result, RejectReason::kBadValue, "reply_mode %d is not MOMENTS (1) or COST (2)",
                  view->reply_mode);
  if (view->reply_mode == kReplyCost && view->cost_kind != HGP_COST_QUADRATIC &&
      view->cost_kind != HGP_COST_SATURATING)
    return reject(result, RejectReason::kBadValue, "cost_kind %d is not QUADRATIC (1) or SATURATING (2)",
                  view->cost_kind);
  if (view->n_targets != 1 && view->n_targets != view->horizon + 1)
    return reject(result, RejectReason::kCountOverLimit, "n_targets %d must be 1 or horizon + 1 = %d",
                  view->n_targets, view->horizon + 1);
  const uint64_t targets = uint64_t(view->n_targets);
  if (!read_array(&in, targets * n_x, &view->x_target_offset, "x_target", result)) return false;
  if (!read_array(&in, n_x * n_x, &view->x_weight_offset, "x_weight", result)) return false;
  view->n_u_target = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends before u_target");
  if (view->n_u_target != 0 && view->n_u_target != view->n_u)
    return reject(result, RejectReason::kCountOverLimit, "n_u_target %d must be 0 or n_u = %d",
                  view->n_u_target, view->n_u);
  if (!read_array(&in, targets * uint64_t(view->n_u_target), &view->u_target_offset, "u_target", result))
    return false;
  view->n_u_weight = in.i32();
  if (in.failed()) return reject(result, RejectReason::kTruncated, "message ends before u_weight");
  if (view->n_u_weight != 0 && view->n_u_weight != view->n_u)
    return reject(result, RejectReason::kCountOverLimit, "n_u_weight %d must be 0 or n_u = %d",
                  view->n_u_weight, view->n_u);
  if (view->cost_kind == HGP_COST_SATURATING && (view->n_u_weight != 0 || view->n_u_target != 0))
    return reject(result, RejectReason::kBadValue, "the saturating cost has no action term");
  const uint64_t nw = uint64_t(view->n_u_weight);
  if (!read_array(&in, nw * nw, &view->u_weight_offset, "u_weight", result)) return false;
  if (in.remaining() != 0)
    return reject(result, RejectReason::kTrailingBytes, "%zu bytes after the last field", in.remaining());
  if (view->reply_mode == kReplyMoments && view->n_candidates > max_moment_candidates(limits))
    return reject(result, RejectReason::kCountOverLimit,
                  "a moments reply carries at most %d candidates for this model and --max-horizon; "
                  "ask for costs or fewer candidates",
                  max_moment_candidates(limits));
  const size_t reply = batch_response_bytes(*view, limits.n_modes);
  const size_t capacity = batch_reply_capacity(limits);
  if (reply > capacity)
    return reject(result, RejectReason::kCountOverLimit,
                  "the reply would take %zu bytes, more than %zu: ask for costs or fewer candidates",
                  reply, capacity);
  return true;
}

}  // namespace

int64_t request_fingerprint() { return hgp::rollout_request_t::getHash(); }
int64_t batch_request_fingerprint() { return hgp::rollout_batch_request_t::getHash(); }
int64_t batch_request_v1_fingerprint() { return hgp::rollout_batch_request_v1_t::getHash(); }

bool is_batch_request(const uint8_t* data, size_t size) {
  if (size < 8) return false;
  const int64_t fingerprint = int64_t(load_be64(data));
  return fingerprint == batch_request_fingerprint() || fingerprint == batch_request_v1_fingerprint();
}

size_t max_request_bytes(const RequestLimits& limits) {
  const size_t n_x = size_t(limits.n_x), n_u = size_t(limits.n_u);
  const size_t steps = size_t(max_policy_steps(limits));
  return 8 + 8 + 8 + wire_string_bytes(kMaxChannelLength) + 3 * 4 + 8 * (n_x + n_x * n_x) + 2 * 4 +
         8 * steps * (n_u * n_x + n_u + n_u * n_u) + 4 + 8 * 2 * n_u + 3 * 4 + 8 + 3 * 8;
}

size_t max_queued_request_bytes(const RequestLimits& limits) {
  const size_t n_x = size_t(limits.n_x), n_u = size_t(limits.n_u);
  const size_t steps = size_t(max_policy_steps(limits)), targets = size_t(limits.max_horizon) + 1;
  const size_t single = max_request_bytes(limits);
  const size_t candidates = size_t(kMaxCandidates);
  const size_t batch = 8 + 8 + 8 + wire_string_bytes(kMaxChannelLength) + 4 * 4 + 8 * (n_x + n_x * n_x) +
                       4 * 4 + 8 * steps * (candidates * (n_u * n_x + n_u) + n_u * n_u) + 4 +
                       8 * 2 * n_u + 3 * 4 + 8 + 3 * 8 + 5 * 1 + 4 + 8 * targets * (n_x + n_u) +
                       8 * n_x * n_x + 4 + 4 + 8 * n_u * n_u;
  return std::max(single, std::min(batch, kMaxBatchRequestBytes));
}

void validate_request(const uint8_t* data, size_t size, const RequestLimits& limits,
                      RequestView* view, Validation* result) {
  *view = RequestView();
  *result = Validation();
  if (validate(data, size, limits, view, result)) {
    result->reason = RejectReason::kNone;
    result->message[0] = 0;
  }
}

}  // namespace hgpd
