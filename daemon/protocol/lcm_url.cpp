#include "lcm_url.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace hgpd {

bool parse_udpm_url(const std::string& url, UdpmUrl* out, std::string* error) {
  *out = UdpmUrl();
  const std::string scheme = "udpm://";
  if (url.compare(0, scheme.size(), scheme) != 0) {
    *error = "LCM URL '" + url + "' is not udpm://GROUP:PORT?...";
    return false;
  }
  const size_t query = url.find('?');
  const std::string address = url.substr(scheme.size(), query == std::string::npos
                                                            ? std::string::npos
                                                            : query - scheme.size());
  const size_t colon = address.find(':');
  const std::string host = address.substr(0, colon);
  in_addr group{};
  if (inet_aton(host.empty() ? "239.255.76.67" : host.c_str(), &group) == 0) {
    *error = "LCM URL '" + url + "': bad multicast address";
    return false;
  }
  out->group = ntohl(group.s_addr);
  out->port = 7667;
  if (colon != std::string::npos) {
    char* end = nullptr;
    const long port = std::strtol(address.c_str() + colon + 1, &end, 10);
    if (*end != 0 || port <= 0 || port > 65535) {
      *error = "LCM URL '" + url + "': bad port";
      return false;
    }
    out->port = uint16_t(port);
  }
  if (query != std::string::npos) {
    std::string rest = url.substr(query + 1);
    while (!rest.empty()) {
      const size_t amp = rest.find('&');
      const std::string option = rest.substr(0, amp);
      rest = amp == std::string::npos ? "" : rest.substr(amp + 1);
      const size_t eq = option.find('=');
      const std::string key = option.substr(0, eq);
      const long long value = eq == std::string::npos ? 0 : std::atoll(option.c_str() + eq + 1);
      if (key == "ttl") out->ttl = int(value);
      if (key == "recv_buf_size") out->recv_buf_size = value;
    }
  }
  return true;
}

void request_recv_buffer(int fd, int64_t bytes) {
  const int size = bytes > 0x7fffffff ? 0x7fffffff : int(bytes);
  if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof(size)) != 0)
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof(size));
}

namespace {

// Calls visit(fd) for each of this process's UDP sockets bound to the URL's port and
// group (or any address).
template <typename Visit>
void for_url_sockets(const UdpmUrl& url, Visit visit) {
  DIR* dir = opendir("/proc/self/fd");
  if (!dir) return;
  while (dirent* entry = readdir(dir)) {
    const int fd = std::atoi(entry->d_name);
    struct stat st;
    if (fd <= 2 || fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
    int type = 0;
    socklen_t length = sizeof(type);
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &length) != 0 || type != SOCK_DGRAM) continue;
    sockaddr_in address{};
    length = sizeof(address);
    if (getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0 ||
        address.sin_family != AF_INET || ntohs(address.sin_port) != url.port)
      continue;
    const uint32_t bound = ntohl(address.sin_addr.s_addr);
    if (bound != url.group && bound != INADDR_ANY) continue;
    visit(fd);
  }
  closedir(dir);
}

}  // namespace

int64_t claim_recv_buffer(const UdpmUrl& url) {
  if (url.recv_buf_size > 0)
    for_url_sockets(url, [&](int fd) { request_recv_buffer(fd, url.recv_buf_size); });
  return granted_recv_buffer(url);
}

int64_t granted_recv_buffer(const UdpmUrl& url) {
  int64_t granted = -1;
  for_url_sockets(url, [&](int fd) {
    int size = 0;
    socklen_t length = sizeof(size);
    if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, &length) == 0) granted = size;
  });
  return granted;
}

int64_t kernel_rmem_max() {
  std::ifstream in("/proc/sys/net/core/rmem_max");
  int64_t value = -1;
  if (!(in >> value)) return -1;
  return value;
}

}  // namespace hgpd
