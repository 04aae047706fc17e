// lcm_url.hpp - what hgpd and hgp-client need to know about an LCM udpm URL, and the
// kernel receive buffer LCM actually got. LCM 1.3.1 asks for SO_RCVBUF = recv_buf_size
// but never says what the kernel granted (it caps at net.core.rmem_max), and large
// replies are lost silently when the buffer is small: so we look at LCM's own socket.
#pragma once

#include <cstdint>
#include <string>

namespace hgpd {

// ttl=0: nothing leaves the host. 4 MB asked for so a 1 MB reply fits in the kernel
// buffer (LCM 1.3.1 loses most large replies with the ~200 KB default).
constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

struct UdpmUrl {
  uint32_t group = 0;          // multicast group, host byte order
  uint16_t port = 0;
  int ttl = -1;                // -1 = not given (LCM's default 0)
  int64_t recv_buf_size = 0;   // 0 = not given
};

// Parses "udpm://A.B.C.D:PORT?opt=v&..." (false with *error for other providers or a
// malformed address).
bool parse_udpm_url(const std::string& url, UdpmUrl* out, std::string* error);

// SO_RCVBUF of this process's UDP socket bound to the URL's group and port (LCM's
// receive socket, after a subscribe), in the kernel's accounting (twice what was asked,
// capped at twice net.core.rmem_max); -1 if none is found.
int64_t granted_recv_buffer(const UdpmUrl& url);

// The same after asking for the URL's recv_buf_size once more with SO_RCVBUFFORCE, which
// is not capped by net.core.rmem_max (a host-wide sysctl, not settable inside a network
// namespace) for a process with CAP_NET_ADMIN (root; the tests' namespaces). Without the
// capability the kernel refuses and nothing changes.
int64_t claim_recv_buffer(const UdpmUrl& url);

// Asks for `bytes` on `fd`: SO_RCVBUFFORCE, or SO_RCVBUF (capped at rmem_max) without the
// capability.
void request_recv_buffer(int fd, int64_t bytes);

// net.core.rmem_max, or -1 if unreadable.
int64_t kernel_rmem_max();

// Bytes of SO_RCVBUF (as getsockopt reports it) that a burst of `payload_bytes` in LCM
// fragments needs on loopback. Measured here: a granted 2 MB holds 31 fragments of
// 65423 B, i.e. 1.03 B of kernel accounting per payload byte; x1.25 and one more
// fragment keep a margin.
inline int64_t recv_buffer_needed(int64_t payload_bytes) {
  return payload_bytes + payload_bytes / 4 + 65536;
}

}  // namespace hgpd
