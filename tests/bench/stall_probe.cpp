#include "stall_probe.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <ctime>

#include "clock.hpp"
#include "thread_placement.hpp"

namespace hgp_bench {

StallProbe::StallProbe(int64_t threshold_ns) : threshold_ns_(threshold_ns) {}

StallProbe::~StallProbe() { stop(); }

void StallProbe::start() {
  if (running_.exchange(true)) return;
  const int n_cpu = int(std::max(1u, std::thread::hardware_concurrency()));
  per_cpu_.assign(size_t(n_cpu), {});
  stalls_.clear();
  for (int cpu = 0; cpu < n_cpu; ++cpu) threads_.emplace_back(&StallProbe::run, this, cpu, &per_cpu_[size_t(cpu)]);
}

void StallProbe::stop() {
  if (!running_.exchange(false)) return;
  for (std::thread& t : threads_) t.join();
  threads_.clear();
  for (const auto& cpu : per_cpu_) stalls_.insert(stalls_.end(), cpu.begin(), cpu.end());
  std::sort(stalls_.begin(), stalls_.end(), [](const Stall& a, const Stall& b) { return a.start_ns < b.start_ns; });
}

void StallProbe::run(int cpu, std::vector<Stall>* out) {
  std::string error;  // a probe that cannot be pinned or raised still measures; realtime() says
  hgpd::pin_thread(pthread_self(), cpu, &error);
  if (!hgpd::make_realtime(pthread_self(), 50, &error)) realtime_ = false;
  out->reserve(4096);
  constexpr int64_t kPeriodNs = 1000000;
  int64_t due = hgpd::monotonic_ns();
  while (running_.load(std::memory_order_relaxed)) {
    due += kPeriodNs;
    const timespec wake{time_t(due / 1000000000), long(due % 1000000000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
    const int64_t now = hgpd::monotonic_ns();
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    if (now - due > threshold_ns_) {
      if (out->size() < out->capacity()) out->push_back({due, now, cpu});
      due = now;  // one stall, not a burst of late wake-ups after it
    }
  }
}

double StallProbe::max_ms() const {
  int64_t longest = 0;
  for (const Stall& s : stalls_) longest = std::max(longest, s.end_ns - s.start_ns);
  return double(longest) * 1e-6;
}

bool StallProbe::overlaps(int64_t from_ns, int64_t to_ns) const {
  for (const Stall& s : stalls_)
    if (s.start_ns <= to_ns && s.end_ns >= from_ns) return true;
  return false;
}

}  // namespace hgp_bench
