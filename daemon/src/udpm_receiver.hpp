// udpm_receiver.hpp - hgpd's own receive path for HGP_ROLLOUT_REQUEST: a minimal
// LCM-wire-compatible UDP multicast receiver (LC02 short messages and LC03 fragments)
// with every size checked, so LCM 1.3.1's receive code never runs in hgpd. LCM is still
// used to publish replies and status; a publish-only lcm_t never opens a receive socket.
//
// Why: LCM 1.3.1's _recv_message_fragment computes the fragment size as
// `datagram size - 20` in uint32 and checks `fragment_offset + frag_size > msg_size` in
// uint32, so a fragment 0 with fragment_offset = 12 + strlen(channel) + 1 followed by an
// 8-byte LC03 datagram (the rest of its header is stale bytes of the previous datagram)
// wraps the sum below msg_size and memcpy()s ~4 GB: SIGSEGV in the receive thread, before
// any hgpd code sees the bytes. See daemon/README.md ("LCM fragment crash").
//
// Wire format (big-endian), as LCM 1.3.1 sends it:
//   LC02: magic 0x4c433032, seqno u32, channel NUL-terminated, payload
//   LC03: magic 0x4c433033, seqno u32, msg_size u32, fragment_offset u32,
//         fragment_no u16, fragments_in_msg u16; fragment 0 then has the channel
//         NUL-terminated (fragment_offset 0), every fragment its data at fragment_offset.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <netinet/in.h>

#include "channels.hpp"
#include "lcm_url.hpp"

struct msghdr;

namespace hgpd {

constexpr uint32_t kLcmMagicShort = 0x4c433032;  // "LC02"
constexpr uint32_t kLcmMagicLong = 0x4c433033;   // "LC03"
constexpr size_t kLcmShortHeaderBytes = 8;
constexpr size_t kLcmLongHeaderBytes = 20;
constexpr int kLcmMaxFragments = 4096;           // per message, far above what LCM sends

// A snapshot of what the receive path saw (datagrams, not requests).
struct UdpmCounts {
  int64_t datagrams = 0;
  int64_t messages = 0;         // complete messages on the channel, handed on
  int64_t other_channel = 0;    // messages (or fragment 0s) for other channels, ignored
  int64_t malformed = 0;        // bad magic, short header, bad channel, inconsistent fragment
  int64_t oversized = 0;        // fragmented messages larger than the reassembly buffers
  int64_t stray_fragments = 0;  // fragments without their fragment 0 (lost, evicted, foreign)
  int64_t evicted = 0;          // incomplete fragment sets replaced by a newer one
};

// The datagram parser and fragment reassembler, independent of sockets (tests and the
// fuzzer feed it bytes). Memory is allocated once, in the constructor.
class LcmFrameAssembler {
 public:
  // Messages on `channel`; fragmented ones up to max_message_bytes, `slots` at a time.
  // Short (unfragmented) messages on `side_channel` too, when one is named (the group's
  // status announcements, which hgpd keeps small).
  LcmFrameAssembler(const char* channel, size_t max_message_bytes, int slots = 8,
                    const char* side_channel = "");

  enum class Result { kNone, kMessage, kOversized, kSideMessage };
  // One datagram from `source` (sender address and port) that arrived at arrival_ns.
  // kMessage: *message and *size are a complete message on the channel, valid until the
  // next feed(), and *message_arrival_ns the arrival of its earliest datagram. kOversized:
  // a fragmented message on the channel too large to reassemble was dropped; *message and
  // *size are then the start of it that came in its fragment 0 (enough to read who sent it
  // and where to answer) and oversized_message_bytes() the size its header declares.
  // kSideMessage: *message and *size are a short message on the side channel.
  Result feed(uint64_t source, const uint8_t* datagram, size_t size, const uint8_t** message,
              size_t* message_size, int64_t arrival_ns = 0, int64_t* message_arrival_ns = nullptr);

  UdpmCounts counts() const;
  size_t max_message_bytes() const { return max_bytes_; }
  size_t oversized_message_bytes() const { return oversized_message_bytes_; }

 private:
  struct Slot {
    bool busy = false;
    uint64_t source = 0;
    uint32_t seqno = 0;
    uint32_t size = 0;
    uint32_t fragments = 0;
    uint32_t received = 0;
    uint64_t bytes = 0;
    uint64_t last_use = 0;
    int64_t first_arrival_ns = 0;
    std::vector<uint8_t> data;  // (max_message_bytes)
    std::vector<uint8_t> have;  // (kLcmMaxFragments) one flag per fragment
  };
  Result feed_long(uint64_t source, const uint8_t* datagram, size_t size,
                   const uint8_t** message, size_t* message_size, int64_t arrival_ns,
                   int64_t* message_arrival_ns);
  Slot* find(uint64_t source, uint32_t seqno);
  Slot* claim(uint64_t source);
  void release(Slot* slot) { slot->busy = false; }
  static void bump(std::atomic<int64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

  std::string channel_;
  std::string side_channel_;  // empty: none
  size_t max_bytes_;
  std::vector<Slot> slots_;
  uint64_t clock_ = 0;
  size_t oversized_message_bytes_ = 0;
  std::atomic<int64_t> datagrams_{0}, messages_{0}, other_channel_{0}, malformed_{0},
      oversized_{0}, stray_{0}, evicted_{0};
};

// A UDP socket that sends to the URL's group and port (*group) on this host's loopback
// too: the URL's ttl (0 if it gives none), IP_MULTICAST_LOOP on. -1 if no socket.
int open_multicast_sender(const UdpmUrl& url, sockaddr_in* group);

// Receives the URL's group and port on a socket of its own (SO_REUSEADDR, like LCM, so
// other LCM processes on the host keep receiving too) and hands complete messages on.
class UdpmReceiver {
 public:
  class Handler {
   public:
    virtual ~Handler() = default;
    // arrival_ns: CLOCK_MONOTONIC when the kernel received the message's first datagram
    // (its socket timestamp), so time the receive thread spent waiting for a CPU counts.
    virtual void on_message(const uint8_t* data, size_t size, int64_t arrival_ns) = 0;
    // A message of message_bytes, more than the receiver reassembles; `start` (start_size
    // bytes) is what its first fragment carried.
    virtual void on_oversized(const uint8_t* /*start*/, size_t /*start_size*/,
                              size_t /*message_bytes*/, int64_t /*arrival_ns*/) {}
    // A short message on the side channel.
    virtual void on_side_message(const uint8_t* /*data*/, size_t /*size*/, int64_t /*arrival_ns*/) {}
  };

  UdpmReceiver(const char* channel, size_t max_message_bytes, const char* side_channel = "");
  ~UdpmReceiver();
  UdpmReceiver(const UdpmReceiver&) = delete;
  UdpmReceiver& operator=(const UdpmReceiver&) = delete;

  // Opens the socket, binds the port, joins the group, asks for url.recv_buf_size.
  bool open(const UdpmUrl& url, std::string* error);
  // Receives until `running` is false (checked at least every poll_ms). Until it hears
  // itself, it also sends a probe (an empty LC02 message on kProbeChannel, the URL's ttl)
  // every 20 ms: right after the first socket of a host joins a group, loopback multicast
  // can take a few hundred ms before it delivers (seen in fresh network namespaces), and a
  // request sent then is lost.
  void run(const std::atomic<bool>& running, Handler* handler, int poll_ms = 50);
  // True once the probe came back: multicast to this socket works.
  bool hearing() const { return hearing_.load(); }
  UdpmCounts counts() const { return assembler_.counts(); }
  int fd() const { return fd_; }

  static constexpr const char* kProbeChannel = kReceiverProbeChannel;

 private:
  void send_probe(int fd, const sockaddr_in& group);
  static int64_t arrival_from(msghdr& header);
  bool is_own_probe(const uint8_t* datagram, size_t size) const;

  UdpmUrl url_;
  uint32_t probe_seqno_ = 0;
  std::atomic<bool> hearing_{false};
  int fd_ = -1;
  LcmFrameAssembler assembler_;
  std::vector<uint8_t> datagram_;  // one UDP datagram, 64 KiB
  bool kernel_timestamps_ = false;  // SO_TIMESTAMPNS granted
};

}  // namespace hgpd
