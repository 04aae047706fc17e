#include "group_protocol.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace hgpd {
namespace {

// The SplitMix64 finalizer: every input bit changes about half the output bits. Its own
// copy on purpose: the weights are wire protocol and must not follow the support library.
uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

uint64_t rendezvous_weight(int64_t daemon_id, int64_t request_id) {
  return mix64(uint64_t(daemon_id) ^ mix64(uint64_t(request_id) + 0x9e3779b97f4a7c15ULL));
}

int64_t new_daemon_id() {
  uint64_t id = 0;
  const int fd = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    if (read(fd, &id, sizeof(id)) != ssize_t(sizeof(id))) id = 0;
    close(fd);
  }
  if (id == 0) {
    const uint64_t now = uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
    id = mix64(now ^ (uint64_t(getpid()) << 32) ^ uint64_t(uintptr_t(&id)));
  }
  return int64_t(id == 0 ? 1 : id);
}

std::string format_daemon_id(int64_t id) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(uint64_t(id)));
  return text;
}

}  // namespace hgpd
