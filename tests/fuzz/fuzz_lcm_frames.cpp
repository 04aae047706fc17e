// fuzz_lcm_frames - libFuzzer target for hgpd's own LCM receive path
// (daemon/src/udpm_receiver.cpp): a sequence of datagrams from a few senders, each
// complete request handed to the request validator as hgpd does.
// Input: records of [sender (1 byte)][length (2 bytes, big-endian)][datagram].
#include <cstdint>
#include <vector>

#include "fuzz_limits.hpp"
#include "request_validator.hpp"
#include "udpm_receiver.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const hgpd::RequestLimits limits = fuzz_request_limits();
  // Small reassembly buffers and few slots, so that oversize and eviction are reached.
  hgpd::LcmFrameAssembler assembler("HGP_ROLLOUT_REQUEST", 2048, 3);
  size_t at = 0;
  while (at + 3 <= size) {
    const uint64_t sender = data[at] % 4;
    const size_t length = (size_t(data[at + 1]) << 8) | data[at + 2];
    at += 3;
    const size_t n = length < size - at ? length : size - at;
    std::vector<uint8_t> datagram(data + at, data + at + n);  // exact size for ASan
    at += n;
    const uint8_t* message = nullptr;
    size_t message_size = 0;
    if (assembler.feed(sender, datagram.data(), datagram.size(), &message, &message_size) ==
        hgpd::LcmFrameAssembler::Result::kMessage) {
      std::vector<uint8_t> copy(message, message + message_size);
      hgpd::RequestView view;
      hgpd::Validation result;
      hgpd::validate_request(copy.data(), copy.size(), limits, &view, &result);
    }
  }
  const hgpd::UdpmCounts c = assembler.counts();
  if (c.messages > c.datagrams) __builtin_trap();
  return 0;
}
