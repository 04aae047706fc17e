#include "propagation.hpp"

#include "hgp/rollout_batch_request_t.hpp"

namespace hgpd {

static_assert(hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED == HGP_PROPAGATE_UNSCENTED &&
                  hgp::rollout_batch_request_t::PROPAGATE_CENTRE_VARIANCE == HGP_PROPAGATE_CENTRE_VARIANCE &&
                  hgp::rollout_batch_request_t::PROPAGATE_LINEARISED == HGP_PROPAGATE_LINEARISED,
              "the LCM constants are the runtime's hgp_propagation values");

namespace {
constexpr const char* kNames[] = {"unscented", "centre", "linearised"};
constexpr int32_t kCount = int32_t(sizeof(kNames) / sizeof(kNames[0]));
}  // namespace

bool is_propagation(int32_t value) { return value >= 0 && value < kCount; }

const char* propagation_name(int32_t value) { return is_propagation(value) ? kNames[value] : "unknown"; }

bool parse_propagation(const std::string& name, int8_t* value) {
  for (int32_t i = 0; i < kCount; ++i)
    if (name == kNames[i]) {
      *value = int8_t(i);
      return true;
    }
  return false;
}

const char* propagation_names() {
  static const std::string names = [] {
    std::string joined;
    for (const char* name : kNames) joined += (joined.empty() ? "" : "|") + std::string(name);
    return joined;
  }();
  return names.c_str();
}

}  // namespace hgpd
