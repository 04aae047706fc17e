#include "reject_reason.hpp"

namespace hgpd {
namespace {
const char* const kNames[] = {
    "none",      "too_short", "fingerprint", "bad_header", "dimension_mismatch",
    "horizon",   "count_over_limit", "truncated", "trailing_bytes", "non_finite",
    "not_psd",   "bad_value", "runtime", "reserved_channel", "oversized",
};
static_assert(sizeof(kNames) / sizeof(kNames[0]) == int(RejectReason::kCount),
              "one name per RejectReason");
}  // namespace

const char* reject_reason_name(RejectReason reason) {
  const int i = int(reason);
  return (i >= 0 && i < int(RejectReason::kCount)) ? kNames[i] : "unknown";
}

}  // namespace hgpd
