// private_netns.cpp - the private network namespace of hgp-bench's daemon commands.
#include "private_netns.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace hgp_bench {
namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

bool in_private_netns() {
  std::ifstream f("/proc/net/dev");
  std::string line;
  int n = 0;
  bool only_lo = true;
  while (std::getline(f, line)) {
    if (++n <= 2) continue;  // two header lines
    std::string name = line.substr(0, line.find(':'));
    name.erase(0, name.find_first_not_of(' '));
    if (name != "lo") only_lo = false;
  }
  return n > 2 && only_lo;
}

std::string self_path() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "";
  buf[n] = 0;
  return buf;
}

std::string hgpd_beside_self() {
  const std::string self = self_path();
  return self.substr(0, self.rfind('/') + 1) + "hgpd";
}

void reexec_in_private_netns(int argc, char** argv, const std::string& extra_flag, std::string* error) {
  std::string cmd = "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec";
  cmd += " " + shell_quote(self_path());
  for (int i = 1; i < argc; ++i) cmd += " " + shell_quote(argv[i]);
  if (!extra_flag.empty()) cmd += " " + extra_flag;
  std::fflush(stdout);
  execlp("unshare", "unshare", "--net", "sh", "-c", cmd.c_str(), (char*)nullptr);
  *error = std::string("cannot run unshare --net (needs root): ") + std::strerror(errno);
}

}  // namespace hgp_bench
