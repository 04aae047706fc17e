// thread_placement.hpp - where and how urgently hgpd's threads run: a worker pinned to
// one CPU (--pin-workers), and SCHED_FIFO for the threads on the request path
// (--realtime-priority), so that a client's or any other normal thread cannot preempt
// a rollout that has a deadline.
#pragma once

#include <pthread.h>

#include <string>

namespace hgpd {

// Confines thread to CPU cpu. False with *error on failure.
bool pin_thread(pthread_t thread, int cpu, std::string* error);

// SCHED_FIFO at priority (1..99). False with *error on failure (EPERM: needs root,
// CAP_SYS_NICE or an RLIMIT_RTPRIO of at least priority).
bool make_realtime(pthread_t thread, int priority, std::string* error);

}  // namespace hgpd
