#include "status_reader.hpp"

#include <cstring>

#include "channels.hpp"
#include "hgp/daemon_status_t.hpp"
#include "wire.hpp"

namespace hgpd {
namespace {

// Strings hgpd writes are short; anything longer is not one of ours.
constexpr size_t kMaxStatusString = 4096;
constexpr int32_t kMaxRejectReasons = 1024;

bool skip_string(WireReader* in) {
  const char* chars = nullptr;
  size_t length = 0;
  return in->string(kMaxStatusString, &chars, &length);
}

// Copies at most 63 bytes into `out` (64 bytes), NUL-terminated.
bool copy_string(WireReader* in, char* out, size_t max_length) {
  const char* chars = nullptr;
  size_t length = 0;
  if (!in->string(max_length, &chars, &length)) return false;
  const size_t n = length < 63 ? length : 63;
  std::memcpy(out, chars, n);
  out[n] = 0;
  return true;
}

bool fail(const char** why, const char* what) {
  *why = what;
  return false;
}

}  // namespace

int64_t status_fingerprint() { return hgp::daemon_status_t::getHash(); }

// Field order as in lcm_types/hgp_daemon_status_t.lcm.
bool read_status(const uint8_t* data, size_t size, PeerStatus* out, const char** why) {
  *out = PeerStatus();
  WireReader in(data, size);
  if (in.i64() != status_fingerprint() || in.failed())
    return fail(why, "fingerprint is not this version's hgp.daemon_status_t");
  out->utime = in.i64();
  if (!copy_string(&in, out->model_name, kMaxStatusString)) return fail(why, "model name");
  if (!skip_string(&in)) return fail(why, "model path");
  out->model_checksum = in.i64();
  in.i32();  // model_reloads
  in.i32();  // model_reload_failures
  out->uptime_us = in.i64();
  out->workers = in.i32();
  out->queue_capacity = in.i32();
  out->queue_depth = in.i32();
  out->received = in.i64();
  out->served = in.i64();
  in.i64();  // degraded
  in.i64();  // deadline_truncated
  in.i64();  // deadline_misses
  out->overloaded = in.i64();
  out->rejected = in.i64();
  in.i64();  // dropped_unanswerable
  const int32_t reasons = in.i32();
  if (in.failed() || reasons < 0 || reasons > kMaxRejectReasons) return fail(why, "reject reasons");
  for (int32_t i = 0; i < reasons; ++i)
    if (!skip_string(&in)) return fail(why, "reject reason");
  size_t counts = 0;
  if (!in.array(uint64_t(reasons), 8, &counts)) return fail(why, "reject counts");
  out->latency_p50_us = in.i64();
  in.i64();  // p90
  out->latency_p99_us = in.i64();
  in.i64();  // max
  in.i32();  // recv_buf_requested
  in.i32();  // recv_buf_granted
  in.f64();  // cost_seconds_per_step
  in.i32();  // cost_calibration_samples
  out->daemon_id = in.i64();
  if (!copy_string(&in, out->request_channel, kMaxChannelLength)) return fail(why, "request channel");
  const int16_t membership = in.i16();
  out->status_period_us = in.i64();
  out->n_x = in.i32();
  out->n_u = in.i32();
  out->max_horizon = in.i32();
  out->max_components = in.i32();
  out->max_mc_samples = in.i32();
  out->group_size = in.i32();
  out->not_owner = in.i64();
  out->statuses_ignored = in.i64();
  if (in.failed()) return fail(why, "truncated");
  if (in.remaining() != 0) return fail(why, "trailing bytes");
  if (membership < 0 || membership > 2) return fail(why, "membership");
  out->membership = Membership(membership);
  if (out->status_period_us <= 0) return fail(why, "status period");
  return true;
}

}  // namespace hgpd
