// private_netns.hpp - how the hgp-bench commands that start hgpd keep their LCM traffic on
// loopback: they re-execute themselves under `unshare --net` with loopback up and multicast
// routed to it (the bench's URL has ttl=0), and find hgpd beside their own executable.
#pragma once

#include <string>

namespace hgp_bench {

// True when the only network interface is lo (we are inside a private namespace).
bool in_private_netns();

// The running executable's path ("" if /proc/self/exe cannot be read).
std::string self_path();

// hgpd next to the running executable.
std::string hgpd_beside_self();

// Re-executes this program with its arguments (and `extra_flag` appended, unless empty) in a
// new network namespace. Returns only on failure, with a one-line reason in *error.
void reexec_in_private_netns(int argc, char** argv, const std::string& extra_flag, std::string* error);

}  // namespace hgp_bench
