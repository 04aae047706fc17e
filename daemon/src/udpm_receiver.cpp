#include "udpm_receiver.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "clock.hpp"
#include "wire.hpp"

namespace hgpd {
namespace {

uint16_t load_be16(const uint8_t* p) { return uint16_t((uint16_t(p[0]) << 8) | p[1]); }

// Length of the NUL-terminated channel at p (at most `available` bytes), or -1 when there
// is no NUL within LCM's 63-character limit or the name is empty.
long channel_length(const uint8_t* p, size_t available) {
  const size_t limit = available < kMaxChannelLength + 1 ? available : kMaxChannelLength + 1;
  const void* nul = std::memchr(p, 0, limit);
  if (!nul) return -1;
  const long length = long(static_cast<const uint8_t*>(nul) - p);
  return length == 0 ? -1 : length;
}

}  // namespace

LcmFrameAssembler::LcmFrameAssembler(const char* channel, size_t max_message_bytes, int slots,
                                     const char* side_channel)
    : channel_(channel), side_channel_(side_channel), max_bytes_(max_message_bytes),
      slots_(size_t(slots > 0 ? slots : 1)) {
  for (Slot& s : slots_) {
    s.data.assign(max_bytes_, 0);
    s.have.assign(size_t(kLcmMaxFragments), 0);
  }
}

UdpmCounts LcmFrameAssembler::counts() const {
  UdpmCounts c;
  c.datagrams = datagrams_.load(std::memory_order_relaxed);
  c.messages = messages_.load(std::memory_order_relaxed);
  c.other_channel = other_channel_.load(std::memory_order_relaxed);
  c.malformed = malformed_.load(std::memory_order_relaxed);
  c.oversized = oversized_.load(std::memory_order_relaxed);
  c.stray_fragments = stray_.load(std::memory_order_relaxed);
  c.evicted = evicted_.load(std::memory_order_relaxed);
  return c;
}

LcmFrameAssembler::Result LcmFrameAssembler::feed(uint64_t source, const uint8_t* datagram,
                                                  size_t size, const uint8_t** message,
                                                  size_t* message_size, int64_t arrival_ns,
                                                  int64_t* message_arrival_ns) {
  bump(datagrams_);
  if (size < kLcmShortHeaderBytes) {
    bump(malformed_);
    return Result::kNone;
  }
  const uint32_t magic = load_be32(datagram);
  if (magic == kLcmMagicLong)
    return feed_long(source, datagram, size, message, message_size, arrival_ns, message_arrival_ns);
  if (magic != kLcmMagicShort) {
    bump(malformed_);
    return Result::kNone;
  }
  const uint8_t* name = datagram + kLcmShortHeaderBytes;
  const long length = channel_length(name, size - kLcmShortHeaderBytes);
  if (length < 0) {
    bump(malformed_);
    return Result::kNone;
  }
  const size_t header = kLcmShortHeaderBytes + size_t(length) + 1;
  if (!side_channel_.empty() && size_t(length) == side_channel_.size() &&
      std::memcmp(name, side_channel_.data(), side_channel_.size()) == 0) {
    *message = datagram + header;
    *message_size = size - header;
    if (message_arrival_ns) *message_arrival_ns = arrival_ns;
    return Result::kSideMessage;
  }
  if (size_t(length) != channel_.size() || std::memcmp(name, channel_.data(), channel_.size()) != 0) {
    bump(other_channel_);
    return Result::kNone;
  }
  // A short message is handed on whatever its size: it is in the datagram already, and the
  // request validator answers one that is too long.
  *message = datagram + header;
  *message_size = size - header;
  if (message_arrival_ns) *message_arrival_ns = arrival_ns;
  bump(messages_);
  return Result::kMessage;
}

LcmFrameAssembler::Slot* LcmFrameAssembler::find(uint64_t source, uint32_t seqno) {
  for (Slot& s : slots_)
    if (s.busy && s.source == source && s.seqno == seqno) return &s;
  return nullptr;
}

// LCM keeps one fragment set per sender: a new fragment 0 from a sender replaces its older
// incomplete set; otherwise a free slot, else the least recently used one.
LcmFrameAssembler::Slot* LcmFrameAssembler::claim(uint64_t source) {
  Slot* chosen = nullptr;
  for (Slot& s : slots_)
    if (s.busy && s.source == source) chosen = &s;
  if (!chosen)
    for (Slot& s : slots_)
      if (!s.busy) {
        chosen = &s;
        break;
      }
  if (!chosen) {
    chosen = &slots_[0];
    for (Slot& s : slots_)
      if (s.last_use < chosen->last_use) chosen = &s;
  }
  if (chosen->busy) bump(evicted_);
  chosen->busy = false;
  return chosen;
}

LcmFrameAssembler::Result LcmFrameAssembler::feed_long(uint64_t source, const uint8_t* datagram,
                                                       size_t size, const uint8_t** message,
                                                       size_t* message_size, int64_t arrival_ns,
                                                       int64_t* message_arrival_ns) {
  // The whole 20-byte header must be in this datagram (LCM 1.3.1 reads it from stale
  // buffer bytes when it is not: the crash of issue 9).
  if (size < kLcmLongHeaderBytes) {
    bump(malformed_);
    return Result::kNone;
  }
  const uint32_t seqno = load_be32(datagram + 4);
  const uint32_t msg_size = load_be32(datagram + 8);
  const uint32_t offset = load_be32(datagram + 12);
  const uint32_t fragment = load_be16(datagram + 16);
  const uint32_t fragments = load_be16(datagram + 18);
  const uint8_t* payload = datagram + kLcmLongHeaderBytes;
  size_t payload_size = size - kLcmLongHeaderBytes;
  if (fragments == 0 || fragments > uint32_t(kLcmMaxFragments) || fragment >= fragments) {
    bump(malformed_);
    return Result::kNone;
  }
  Slot* slot = nullptr;
  if (fragment == 0) {
    const long length = channel_length(payload, payload_size);
    if (length < 0 || offset != 0) {
      bump(malformed_);
      return Result::kNone;
    }
    if (size_t(length) != channel_.size() ||
        std::memcmp(payload, channel_.data(), channel_.size()) != 0) {
      bump(other_channel_);
      return Result::kNone;
    }
    payload += size_t(length) + 1;
    payload_size -= size_t(length) + 1;
    if (msg_size > max_bytes_) {
      bump(oversized_);
      if (Slot* old = find(source, seqno)) release(old);
      *message = payload;
      *message_size = payload_size < msg_size ? payload_size : msg_size;
      oversized_message_bytes_ = msg_size;
      if (message_arrival_ns) *message_arrival_ns = arrival_ns;
      return Result::kOversized;
    }
    slot = find(source, seqno);
    if (slot && (slot->size != msg_size || slot->fragments != fragments)) {
      release(slot);
      slot = nullptr;
    }
    if (!slot) {
      slot = claim(source);
      slot->busy = true;
      slot->source = source;
      slot->seqno = seqno;
      slot->size = msg_size;
      slot->fragments = fragments;
      slot->received = 0;
      slot->bytes = 0;
      slot->first_arrival_ns = arrival_ns;
      std::memset(slot->have.data(), 0, fragments);
    }
  } else {
    slot = find(source, seqno);
    if (!slot) {
      bump(stray_);
      return Result::kNone;
    }
    if (slot->size != msg_size || slot->fragments != fragments) {
      bump(malformed_);
      release(slot);
      return Result::kNone;
    }
  }
  slot->last_use = ++clock_;
  // 64-bit arithmetic: offset + payload_size cannot wrap.
  if (uint64_t(offset) + uint64_t(payload_size) > uint64_t(slot->size)) {
    bump(malformed_);
    release(slot);
    return Result::kNone;
  }
  if (slot->have[fragment]) return Result::kNone;  // a duplicate: the first copy counts
  if (payload_size > 0) std::memcpy(slot->data.data() + offset, payload, payload_size);
  slot->have[fragment] = 1;
  slot->received += 1;
  slot->bytes += payload_size;
  if (slot->received < slot->fragments) return Result::kNone;
  release(slot);
  if (slot->bytes != slot->size) {  // overlapping fragments left a hole
    bump(malformed_);
    return Result::kNone;
  }
  *message = slot->data.data();
  *message_size = slot->size;
  if (message_arrival_ns) *message_arrival_ns = slot->first_arrival_ns;
  bump(messages_);
  return Result::kMessage;
}

UdpmReceiver::UdpmReceiver(const char* channel, size_t max_message_bytes, const char* side_channel)
    : assembler_(channel, max_message_bytes, 8, side_channel), datagram_(65536) {}

UdpmReceiver::~UdpmReceiver() {
  if (fd_ >= 0) close(fd_);
}

int open_multicast_sender(const UdpmUrl& url, sockaddr_in* group) {
  *group = sockaddr_in{};
  group->sin_family = AF_INET;
  group->sin_addr.s_addr = htonl(url.group);
  group->sin_port = htons(url.port);
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  const unsigned char ttl = (unsigned char)(url.ttl > 0 ? url.ttl : 0), loop = 1;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl));
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof(loop));
  return fd;
}

// The probe is "LC02", a sequence number with the top bit set, the channel, then 8 bytes
// that name this receiver (pid and object address), so another hgpd's probe is not ours.
void UdpmReceiver::send_probe(int fd, const sockaddr_in& group) {
  uint8_t probe[8 + 32 + 8];
  const size_t channel = std::strlen(kProbeChannel);
  store_be32(probe, kLcmMagicShort);
  store_be32(probe + 4, 0x80000000u | probe_seqno_++);
  std::memcpy(probe + 8, kProbeChannel, channel + 1);
  store_be64(probe + 8 + channel + 1, (uint64_t(getpid()) << 48) ^ uint64_t(uintptr_t(this)));
  sendto(fd, probe, 8 + channel + 1 + 8, 0, reinterpret_cast<const sockaddr*>(&group), sizeof(group));
}

bool UdpmReceiver::is_own_probe(const uint8_t* d, size_t size) const {
  const size_t channel = std::strlen(kProbeChannel);
  if (size != 8 + channel + 1 + 8 || load_be32(d) != kLcmMagicShort ||
      std::memcmp(d + 8, kProbeChannel, channel + 1) != 0)
    return false;
  return load_be64(d + 8 + channel + 1) ==
         ((uint64_t(getpid()) << 48) ^ uint64_t(uintptr_t(this)));
}

bool UdpmReceiver::open(const UdpmUrl& url, std::string* error) {
  url_ = url;
  auto fail = [&](const char* what) {
    *error = std::string("receive socket: ") + what + ": " + std::strerror(errno);
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
    return false;
  };
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return fail("socket");
  const int one = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) != 0)
    return fail("SO_REUSEADDR");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  address.sin_port = htons(url.port);
  if (bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) return fail("bind");
  if (url.recv_buf_size > 0) request_recv_buffer(fd_, url.recv_buf_size);
  // The kernel stamps each datagram as it arrives: the deadline runs from then, not from
  // whenever this thread next got a CPU.
  kernel_timestamps_ = setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) == 0;
  ip_mreq membership{};
  membership.imr_multiaddr.s_addr = htonl(url.group);
  membership.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof(membership)) != 0)
    return fail("IP_ADD_MEMBERSHIP");
  return true;
}

// The datagram's SO_TIMESTAMPNS stamp (CLOCK_REALTIME) as CLOCK_MONOTONIC: now minus its
// age. An age below zero or over a second (the wall clock was stepped) is not believed.
int64_t UdpmReceiver::arrival_from(msghdr& header) {
  const int64_t now = monotonic_ns();
  for (cmsghdr* c = CMSG_FIRSTHDR(&header); c; c = CMSG_NXTHDR(&header, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp;
    std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
    timespec wall;
    clock_gettime(CLOCK_REALTIME, &wall);
    const int64_t age = (int64_t(wall.tv_sec) - int64_t(stamp.tv_sec)) * 1000000000 +
                        (int64_t(wall.tv_nsec) - int64_t(stamp.tv_nsec));
    return age >= 0 && age < 1000000000 ? now - age : now;
  }
  return now;
}

void UdpmReceiver::run(const std::atomic<bool>& running, Handler* handler, int poll_ms) {
  sockaddr_in group;
  int probe_fd = open_multicast_sender(url_, &group);
  int probes_left = 500;  // 10 s; then give up probing (hearing() stays false)
  while (running.load()) {
    if (!hearing_.load() && probe_fd >= 0) {
      if (probes_left-- > 0) {
        send_probe(probe_fd, group);
      } else {
        close(probe_fd);
        probe_fd = -1;
      }
    }
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, hearing_.load() || probe_fd < 0 ? poll_ms : 20) <= 0) continue;
    for (;;) {  // drain what is there, then look at `running` again
      sockaddr_in from{};
      iovec data{datagram_.data(), datagram_.size()};
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
      msghdr header{};
      header.msg_name = &from;
      header.msg_namelen = sizeof(from);
      header.msg_iov = &data;
      header.msg_iovlen = 1;
      header.msg_control = control;
      header.msg_controllen = sizeof(control);
      const ssize_t n = recvmsg(fd_, &header, MSG_DONTWAIT);
      if (n < 0) break;  // EAGAIN (or an error: poll again)
      const int64_t arrival_ns = kernel_timestamps_ ? arrival_from(header) : monotonic_ns();
      if (!hearing_.load() && is_own_probe(datagram_.data(), size_t(n))) {
        hearing_ = true;
        if (probe_fd >= 0) close(probe_fd);
        probe_fd = -1;
        continue;
      }
      const uint64_t source = (uint64_t(ntohl(from.sin_addr.s_addr)) << 16) | ntohs(from.sin_port);
      const uint8_t* message = nullptr;
      size_t size = 0;
      int64_t message_arrival_ns = 0;
      const LcmFrameAssembler::Result r = assembler_.feed(source, datagram_.data(), size_t(n), &message,
                                                          &size, arrival_ns, &message_arrival_ns);
      if (r == LcmFrameAssembler::Result::kMessage) handler->on_message(message, size, message_arrival_ns);
      if (r == LcmFrameAssembler::Result::kSideMessage)
        handler->on_side_message(message, size, message_arrival_ns);
      if (r == LcmFrameAssembler::Result::kOversized)
        handler->on_oversized(message, size, assembler_.oversized_message_bytes(), message_arrival_ns);
      if (!running.load()) break;
    }
  }
  if (probe_fd >= 0) close(probe_fd);
}

}  // namespace hgpd
