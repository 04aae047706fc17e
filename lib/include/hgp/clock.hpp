// hgp/clock.hpp - CLOCK_MONOTONIC nanoseconds, the clock of hgp_rollout_request.deadline_ns
// (for callers that set deadlines; the rollout's own checks and pacing use it too), and the
// calling thread's CPU time (pacing's share of the core). Header-only C++; the C API
// needs neither.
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
