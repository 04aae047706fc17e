// daemon_stats.hpp - counters and a latency histogram shared by the receive thread and
// the workers: lock-free atomics, fixed memory, read by the status publisher.
#pragma once

#include <atomic>
#include <cstdint>

#include "reject_reason.hpp"
#include "response_encoder.hpp"

namespace hgpd {

struct LatencyPercentiles {
  int64_t p50_us = 0, p90_us = 0, p99_us = 0, max_us = 0;
  int64_t count = 0;
};

class DaemonStats {
 public:
  std::atomic<int64_t> received{0};
  std::atomic<int64_t> served{0};  // OK, degraded or deadline truncated
  std::atomic<int64_t> degraded{0};
  std::atomic<int64_t> deadline_truncated{0};
  std::atomic<int64_t> deadline_misses{0};
  std::atomic<int64_t> overloaded{0};
  std::atomic<int64_t> rejected{0};  // answered bad request / model mismatch / internal error
  std::atomic<int64_t> dropped_unanswerable{0};
  std::atomic<int64_t> publish_failures{0};
  std::atomic<int64_t> not_owner{0};         // requests another group member owned, dropped
  std::atomic<int64_t> statuses_ignored{0};  // malformed status messages of other daemons
  std::atomic<int32_t> model_reloads{0};
  std::atomic<int32_t> model_reload_failures{0};

  void count_reject(RejectReason reason) { reject_counts_[int(reason)].fetch_add(1); }
  int64_t reject_count(RejectReason reason) const { return reject_counts_[int(reason)].load(); }

  // Counts one answer of `status`; latency from receipt to publish.
  void count_response(ResponseStatus status, int64_t latency_us);

  // Percentiles of the latencies recorded since the last call (then starts a new period).
  LatencyPercentiles take_latency_period();

  // Every reply names its daemon (set once, before any thread serves).
  int64_t daemon_id = 0;

  // Response sequence numbers: 1, 2, 3, ... across all threads.
  int64_t next_sequence() { return sequence_.fetch_add(1) + 1; }

 private:
  void record_latency(int64_t latency_us);
  // Bucket b holds latencies in [edge(b), edge(b+1)): 8 buckets per power of two from 1 us.
  static constexpr int kBuckets = 8 * 32;
  static int bucket_of(int64_t us);
  static int64_t bucket_upper_us(int b);
  std::atomic<int64_t> histogram_[kBuckets] = {};
  std::atomic<int64_t> period_max_us_{0};
  std::atomic<int64_t> reject_counts_[int(RejectReason::kCount)] = {};
  std::atomic<int64_t> sequence_{0};
};

}  // namespace hgpd
