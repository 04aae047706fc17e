// stall_probe.hpp - how long the machine itself kept a ready thread off its CPU during a
// benchmark (cyclictest's idea). One thread per CPU, pinned, at SCHED_FIFO when the
// process may (so no thread of ours delays it), wakes every millisecond on an absolute
// timer and records by how much it was late. On a shared virtual machine the host
// deschedules whole vCPUs for tens of milliseconds now and then; a deadline miss that
// overlaps such a stall says nothing about hgpd.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace hgp_bench {

struct Stall {
  int64_t start_ns, end_ns;  // CLOCK_MONOTONIC: when the wake-up was due, when it happened
  int cpu;
};

class StallProbe {
 public:
  // Wake-ups later than threshold_ns are recorded as stalls.
  explicit StallProbe(int64_t threshold_ns = 2000000);
  ~StallProbe();
  StallProbe(const StallProbe&) = delete;
  StallProbe& operator=(const StallProbe&) = delete;

  void start();
  void stop();  // joins; the figures below are valid after it

  bool realtime() const { return realtime_.load(); }  // every probe thread got SCHED_FIFO
  int64_t wakeups() const { return wakeups_.load(); }
  const std::vector<Stall>& stalls() const { return stalls_; }
  double max_ms() const;
  // True when a recorded stall overlaps [from_ns, to_ns].
  bool overlaps(int64_t from_ns, int64_t to_ns) const;

 private:
  void run(int cpu, std::vector<Stall>* out);

  int64_t threshold_ns_;
  std::atomic<bool> running_{false}, realtime_{true};
  std::atomic<int64_t> wakeups_{0};
  std::vector<std::thread> threads_;
  std::vector<std::vector<Stall>> per_cpu_;
  std::vector<Stall> stalls_;
};

}  // namespace hgp_bench
