// hgpd's receive path: which arrival time a reassembled message carries (the assembler,
// in process), and that the deadline clock starts when the kernel received a request,
// not when the receive thread got round to it (a real socket: [lcm], private namespace).
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "clock.hpp"
#include "daemon_test_support.hpp"
#include "lcm_url.hpp"
#include "udpm_receiver.hpp"
#include "wire.hpp"

namespace {

const char* const kChannel = "HGP_ROLLOUT_REQUEST";

void append(std::vector<uint8_t>* d, const void* bytes, size_t n) {
  const size_t at = d->size();
  d->resize(at + n);
  std::memcpy(d->data() + at, bytes, n);
}

std::vector<uint8_t> short_message(uint32_t seqno, const std::string& payload) {
  std::vector<uint8_t> d(8);
  hgpd::store_be32(d.data(), hgpd::kLcmMagicShort);
  hgpd::store_be32(d.data() + 4, seqno);
  append(&d, kChannel, std::strlen(kChannel) + 1);
  append(&d, payload.data(), payload.size());
  return d;
}

// Fragment `index` of `count` of a message of msg_size bytes; data is that fragment's part.
std::vector<uint8_t> fragment(uint32_t seqno, uint32_t msg_size, uint32_t offset, uint16_t index,
                              uint16_t count, const std::string& data) {
  std::vector<uint8_t> d(20);
  hgpd::store_be32(d.data(), hgpd::kLcmMagicLong);
  hgpd::store_be32(d.data() + 4, seqno);
  hgpd::store_be32(d.data() + 8, msg_size);
  hgpd::store_be32(d.data() + 12, offset);
  d[16] = uint8_t(index >> 8), d[17] = uint8_t(index);
  d[18] = uint8_t(count >> 8), d[19] = uint8_t(count);
  if (index == 0) append(&d, kChannel, std::strlen(kChannel) + 1);
  append(&d, data.data(), data.size());
  return d;
}

}  // namespace

TEST_CASE("a short message carries its datagram's arrival time", "[udpm]") {
  hgpd::LcmFrameAssembler assembler(kChannel, 1 << 16);
  const std::vector<uint8_t> d = short_message(7, "payload");
  const uint8_t* message = nullptr;
  size_t size = 0;
  int64_t arrival = -1;
  REQUIRE(assembler.feed(1, d.data(), d.size(), &message, &size, 123456789, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kMessage);
  CHECK(std::string(reinterpret_cast<const char*>(message), size) == "payload");
  CHECK(arrival == 123456789);
}

TEST_CASE("a fragmented message carries its first fragment's arrival time", "[udpm]") {
  hgpd::LcmFrameAssembler assembler(kChannel, 1 << 16);
  const std::string whole = "first half|second half";
  const uint32_t cut = 11;
  const std::vector<uint8_t> f0 = fragment(9, uint32_t(whole.size()), 0, 0, 2, whole.substr(0, cut));
  const std::vector<uint8_t> f1 = fragment(9, uint32_t(whole.size()), cut, 1, 2, whole.substr(cut));
  const uint8_t* message = nullptr;
  size_t size = 0;
  int64_t arrival = -1;
  REQUIRE(assembler.feed(1, f0.data(), f0.size(), &message, &size, 1000, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kNone);
  REQUIRE(assembler.feed(1, f1.data(), f1.size(), &message, &size, 5000, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kMessage);
  CHECK(std::string(reinterpret_cast<const char*>(message), size) == whole);
  CHECK(arrival == 1000);

  // The same sequence number again later (a new message, not a duplicate of the old set).
  REQUIRE(assembler.feed(1, f0.data(), f0.size(), &message, &size, 9000, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kNone);
  REQUIRE(assembler.feed(1, f1.data(), f1.size(), &message, &size, 9500, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kMessage);
  CHECK(arrival == 9000);
}

TEST_CASE("an oversized fragmented message hands on the start its first fragment carried", "[udpm]") {
  // Issue 16: the start holds the request id and reply channel, so hgpd can answer it.
  hgpd::LcmFrameAssembler assembler(kChannel, 1000);
  const std::string start = "the first bytes of a message of 5000";
  const std::vector<uint8_t> f0 = fragment(9, 5000, 0, 0, 5, start);
  const uint8_t* message = nullptr;
  size_t size = 0;
  int64_t arrival = 0;
  REQUIRE(assembler.feed(1, f0.data(), f0.size(), &message, &size, 777, &arrival) ==
          hgpd::LcmFrameAssembler::Result::kOversized);
  CHECK(std::string(reinterpret_cast<const char*>(message), size) == start);
  CHECK(assembler.oversized_message_bytes() == 5000);
  CHECK(arrival == 777);
  CHECK(assembler.counts().oversized == 1);
}

namespace {

struct Recorder : hgpd::UdpmReceiver::Handler {
  void on_message(const uint8_t* data, size_t size, int64_t arrival_ns) override {
    payload.assign(reinterpret_cast<const char*>(data), size);
    arrival = arrival_ns;
    handled = hgpd::monotonic_ns();
    running->store(false);
  }
  std::atomic<bool>* running = nullptr;
  std::string payload;
  int64_t arrival = 0, handled = 0;
};

}  // namespace

TEST_CASE("a request waiting in the socket is dated by its arrival, not by when it was read",
          "[.][lcm]") {
  if (!hgpd_test::only_loopback_interfaces())
    FAIL("sends multicast: run inside `unshare --net` (see tests/daemon/CMakeLists.txt)");
  hgpd::UdpmUrl url;
  std::string error;
  REQUIRE(hgpd::parse_udpm_url("udpm://239.255.76.67:7667?ttl=0", &url, &error));
  hgpd::UdpmReceiver receiver(kChannel, 1 << 16);
  INFO(error);
  REQUIRE(receiver.open(url, &error));
  // Until the receiver hears its own probe, loopback multicast may not deliver yet.
  std::atomic<bool> running{true};
  Recorder recorder;
  recorder.running = &running;
  {
    std::thread listen([&] { receiver.run(running, &recorder, 5); });
    for (int i = 0; i < 400 && !receiver.hearing(); ++i) usleep(5000);
    running = false;
    listen.join();
  }
  REQUIRE(receiver.hearing());

  sockaddr_in group;
  const int out = hgpd::open_multicast_sender(url, &group);
  REQUIRE(out >= 0);
  const std::vector<uint8_t> d = short_message(1, "late read");
  const int64_t sent = hgpd::monotonic_ns();
  REQUIRE(sendto(out, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&group), sizeof(group)) ==
          ssize_t(d.size()));
  close(out);
  usleep(50000);  // the receive thread is "busy": the datagram waits in the socket buffer

  running = true;
  receiver.run(running, &recorder, 5);
  REQUIRE(recorder.payload == "late read");
  // Dated within a few ms of the send, although handled >= 50 ms after it.
  CHECK(recorder.handled - sent >= 50000000);
  CHECK(recorder.arrival >= sent - 1000000);
  CHECK(recorder.arrival - sent < 10000000);
}
