// group_protocol.hpp - what the daemons of a group and their clients agree on besides the
// status message: the daemon id (in every status and reply) and the rendezvous weight that
// gives each request to one member (daemon/src/group_membership.hpp keeps the live set).
#pragma once

#include <cstdint>
#include <string>

namespace hgpd {

// A 64-bit mix of both ids. Part of the group protocol: every process and version must
// compute the same weights, so it is defined here and never changed.
uint64_t rendezvous_weight(int64_t daemon_id, int64_t request_id);

// A fresh daemon id: 8 bytes of /dev/urandom, else pid, time and an address mixed; never 0.
int64_t new_daemon_id();
// 16 hex digits, as the log, hgp-client --status and the benchmarks print it.
std::string format_daemon_id(int64_t id);

}  // namespace hgpd
