#include "thread_placement.hpp"

#include <sched.h>

#include <cerrno>
#include <cstring>

namespace hgpd {

bool pin_thread(pthread_t thread, int cpu, std::string* error) {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  const int err = pthread_setaffinity_np(thread, sizeof(one), &one);
  if (err != 0) *error = "cannot pin a worker to CPU " + std::to_string(cpu) + ": " + std::strerror(err);
  return err == 0;
}

bool make_realtime(pthread_t thread, int priority, std::string* error) {
  sched_param param{};
  param.sched_priority = priority;
  const int err = pthread_setschedparam(thread, SCHED_FIFO, &param);
  if (err != 0)
    *error = "cannot run at SCHED_FIFO priority " + std::to_string(priority) + ": " + std::strerror(err) +
             (err == EPERM ? " (needs root, CAP_SYS_NICE or ulimit -r >= the priority)" : "");
  return err == 0;
}

}  // namespace hgpd
