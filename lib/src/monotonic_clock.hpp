// monotonic_clock.hpp - CLOCK_MONOTONIC nanoseconds: the clock of
// hgp_rollout_request.deadline_ns (the rollout's deadline checks and pacing, and the tests
// that set deadlines); and the calling thread's CPU time (pacing's share of the core).
#pragma once

#include <cstdint>
#include <ctime>

namespace hgp {

inline int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline int64_t thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace hgp
