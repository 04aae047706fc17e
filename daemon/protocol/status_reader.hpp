// status_reader.hpp - reads another daemon's hgp.daemon_status_t from raw bytes without
// the generated decode() (which resizes its arrays to whatever count the wire says): every
// count and string is checked against the bytes left, nothing is allocated.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hgpd {

// Membership states (hgp.daemon_status_t's MEMBERSHIP_* constants).
enum class Membership : int16_t { kServing = 0, kJoining = 1, kLeaving = 2 };

// What a group member needs from a status, and what `hgp-client --status` prints.
struct PeerStatus {
  int64_t utime = 0;
  int64_t daemon_id = 0;
  char request_channel[64] = {0};
  char model_name[64] = {0};  // cut to 63 bytes
  int64_t model_checksum = 0;
  Membership membership = Membership::kServing;
  int64_t status_period_us = 0;
  int64_t uptime_us = 0;
  int32_t workers = 0, queue_capacity = 0, queue_depth = 0;
  int64_t received = 0, served = 0, overloaded = 0, rejected = 0, not_owner = 0;
  int64_t statuses_ignored = 0;
  int64_t latency_p50_us = 0, latency_p99_us = 0;
  int32_t n_x = 0, n_u = 0, max_horizon = 0, max_components = 0, max_mc_samples = 0;
  int32_t group_size = 0;
};

// False with a short *why (a static string) when the bytes are not a well-formed status.
bool read_status(const uint8_t* data, size_t size, PeerStatus* out, const char** why);

// The fingerprint hgp.daemon_status_t has on the wire.
int64_t status_fingerprint();

}  // namespace hgpd
