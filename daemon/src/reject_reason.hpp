// reject_reason.hpp - why a request was refused: one counter per reason in the status
// message, and the response status each maps to.
#pragma once

namespace hgpd {

enum class RejectReason : int {
  kNone = 0,
  kTooShort,           // shorter than the 8-byte fingerprint
  kFingerprint,        // not a hgp.rollout_request_t (or another version of it)
  kBadHeader,          // request id or reply channel unreadable or invalid
  kDimensionMismatch,  // n_x, n_u or the initial mode do not fit the model
  kHorizon,            // horizon < 1 or over --max-horizon
  kCountOverLimit,     // an array count or option over the daemon's limits
  kTruncated,          // the message ends before its counts say
  kTrailingBytes,      // bytes left after the last field
  kNonFinite,          // NaN or Inf (or a magnitude over 1e100) in a number
  kNotPsd,             // a covariance not symmetric positive semi-definite
  kBadValue,           // another out-of-range value (u_min > u_max, negative deadline, ...)
  kRuntime,            // the runtime refused the request or failed
  kReservedChannel,    // the reply channel is one of hgp's own (channels.hpp): not answered
  kOversized,          // larger than the largest request for the model and limits
  kCount               // sentinel
};

// Short stable name, e.g. "fingerprint", used as the status message's counter label.
const char* reject_reason_name(RejectReason reason);

// True when the reason means "this model cannot serve it" rather than "malformed".
inline bool is_model_mismatch(RejectReason reason) {
  return reason == RejectReason::kDimensionMismatch;
}

}  // namespace hgpd
