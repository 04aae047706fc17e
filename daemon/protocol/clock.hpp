// clock.hpp - the runtime's clocks (hgp/clock.hpp) under hgpd's names: CLOCK_MONOTONIC
// nanoseconds, the clock of hgp_rollout_request.deadline_ns, and the calling thread's CPU
// time.
#pragma once

#include "hgp/clock.hpp"

namespace hgpd {

using hgp::monotonic_ns;
using hgp::thread_cpu_ns;

}  // namespace hgpd
