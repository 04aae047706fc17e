// channels.hpp - the LCM channels hgp itself uses. A request may not name one as its reply
// channel: the reply would land where listeners expect another type (or another request).
#pragma once

#include <cstddef>
#include <cstring>
#include <initializer_list>
#include <string>

namespace hgpd {

constexpr const char* kRequestChannel = "HGP_ROLLOUT_REQUEST";  // default --request-channel
constexpr const char* kStatusChannel = "HGP_STATUS";            // default --status-channel
constexpr const char* kRobotStateChannel = "HGP_ROBOT_STATE";        // hgp-sim arm --play
constexpr const char* kReceiverProbeChannel = "HGPD_RECEIVER_PROBE";  // udpm_receiver.hpp
constexpr size_t kMaxChannelLength = 63;  // LCM_MAX_CHANNEL_NAME_LENGTH

// True when the `length` bytes at `name` are one of the channels above.
inline bool is_reserved_channel(const char* name, size_t length) {
  for (const char* reserved : {kRequestChannel, kStatusChannel, kRobotStateChannel, kReceiverProbeChannel})
    if (std::strlen(reserved) == length && std::memcmp(reserved, name, length) == 0) return true;
  return false;
}

// A channel name hgp accepts (flags and reply channels): 1..63 printable bytes, no spaces.
inline bool is_valid_channel_name(const char* name, size_t length) {
  if (length == 0 || length > kMaxChannelLength) return false;
  for (size_t i = 0; i < length; ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (c < 0x21 || c > 0x7e) return false;
  }
  return true;
}

// Checks a --request-channel / --status-channel pair: valid names, different, and neither
// one that hgp uses for another type. False with a one-line *error.
inline bool check_channel_pair(const std::string& request, const std::string& status,
                               std::string* error) {
  for (const std::string* c : {&request, &status})
    if (!is_valid_channel_name(c->data(), c->size())) {
      *error = "channel '" + *c + "' must be 1..63 printable bytes without spaces";
      return false;
    }
  if (request == status) {
    *error = "--request-channel and --status-channel must differ (both '" + request + "')";
    return false;
  }
  auto used_for_other = [](const std::string& c, const char* own_default) {
    for (const char* r : {kRequestChannel, kStatusChannel, kRobotStateChannel, kReceiverProbeChannel})
      if (c == r && std::strcmp(r, own_default) != 0) return true;
    return false;
  };
  if (used_for_other(request, kRequestChannel) || used_for_other(status, kStatusChannel)) {
    *error = "channel '" + (used_for_other(request, kRequestChannel) ? request : status) +
             "' is one of hgp's own channels for another message type";
    return false;
  }
  return true;
}

}  // namespace hgpd
