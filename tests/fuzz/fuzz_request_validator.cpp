// fuzz_request_validator - libFuzzer target for hgpd's raw request path: the structural
// validator (daemon/src/request_validator.cpp) on the bytes of one LCM message, then, for
// a message it accepts, the value checks and copies of request_values.cpp (batch_values.cpp
// for a batch request, version 2 or 1). The limits are those of a small model (n_x 2, n_u 1,
// 3 modes) so the seed corpus's requests are valid.
#include <cstdint>
#include <cstring>
#include <vector>

#include "batch_values.hpp"
#include "fuzz_limits.hpp"
#include "request_validator.hpp"
#include "request_values.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const hgpd::RequestLimits limits = fuzz_request_limits();
  static hgpd::RequestValues values(limits);
  // A copy of exactly `size` bytes, so ASan sees any read past the message.
  std::vector<uint8_t> message(data, data + size);
  hgpd::RequestView view;
  hgpd::Validation result;
  hgpd::validate_request(message.data(), message.size(), limits, &view, &result);
  if (std::memchr(result.message, 0, sizeof(result.message)) == nullptr) __builtin_trap();
  if (result.answerable) {  // the reply channel must lie inside the message
    if (view.reply_channel_offset + view.reply_channel_length >= size) __builtin_trap();
  }
  if (!result.ok()) return 0;
  if (size > hgpd::max_queued_request_bytes(limits)) __builtin_trap();  // a queue slot holds it
  if (view.batch) {
    static hgpd::BatchValues batch_values(limits);
    hgp_batch_request batch;
    hgpd::Validation checked;
    batch_values.decode(message.data(), view, &batch, &checked);
    return 0;
  }
  if (size > hgpd::max_request_bytes(limits)) __builtin_trap();  // a single request's slot too
  hgp_rollout_request request;
  hgpd::Validation checked;
  values.decode(message.data(), view, &request, &checked);
  return 0;
}
