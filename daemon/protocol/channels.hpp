// channels.hpp - the LCM channels hgp itself uses. A request may not name one as its reply
// channel: the reply would land where listeners expect another type (or another request).
#pragma once

#include <cstddef>
#include <cstring>
#include <initializer_list>

namespace hgpd {

constexpr const char* kRequestChannel = "HGP_ROLLOUT_REQUEST";
constexpr const char* kStatusChannel = "HGP_STATUS";
constexpr const char* kRobotStateChannel = "HGP_ROBOT_STATE";        // hgp-sim arm --play
constexpr const char* kReceiverProbeChannel = "HGPD_RECEIVER_PROBE";  // udpm_receiver.hpp

// True when the `length` bytes at `name` are one of the channels above.
inline bool is_reserved_channel(const char* name, size_t length) {
  for (const char* reserved : {kRequestChannel, kStatusChannel, kRobotStateChannel, kReceiverProbeChannel})
    if (std::strlen(reserved) == length && std::memcmp(reserved, name, length) == 0) return true;
  return false;
}

}  // namespace hgpd
