// hgpd - the LCM rollout daemon (see daemon/src/daemon.hpp and hgpd --help).
#include <cstdio>
#include <string>

#include "daemon.hpp"
#include "daemon_options.hpp"

int main(int argc, char** argv) {
  hgpd::DaemonOptions options;
  std::string error;
  const int parsed = hgpd::parse_daemon_options(argc, argv, &options, &error);
  if (parsed == 1) return 0;
  if (parsed < 0) {
    std::fprintf(stderr, "hgpd: %s\n", error.c_str());
    return 2;
  }
  hgpd::block_daemon_signals();  // before any thread exists, so all inherit the mask
  hgpd::Daemon daemon(options);
  if (!daemon.start(&error)) {
    std::fprintf(stderr, "hgpd: %s\n", error.c_str());
    return daemon.stopped_by_signal() ? 0 : 1;
  }
  return daemon.run_until_signal();
}
