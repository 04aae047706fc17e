#include "status_report.hpp"

#include <chrono>

#include "hgp/daemon_status_t.hpp"

namespace hgpd {

std::vector<uint8_t> encode_status(const StatusContext& c, DaemonStats* stats) {
  hgp::daemon_status_t s;
  s.utime = std::chrono::duration_cast<std::chrono::microseconds>(
                std::chrono::system_clock::now().time_since_epoch())
                .count();
  s.model_name = c.model ? c.model->info().name : "";
  s.model_path = c.model ? c.model->path() : "";
  s.model_checksum = c.model ? int64_t(c.model->info().checksum) : 0;
  s.model_reloads = stats->model_reloads.load();
  s.model_reload_failures = stats->model_reload_failures.load();
  s.uptime_us = c.uptime_us;
  s.workers = c.workers;
  s.queue_capacity = c.queue_capacity;
  s.queue_depth = c.queue_depth;
  s.received = stats->received.load();
  s.served = stats->served.load();
  s.degraded = stats->degraded.load();
  s.deadline_truncated = stats->deadline_truncated.load();
  s.deadline_misses = stats->deadline_misses.load();
  s.overloaded = stats->overloaded.load();
  s.rejected = stats->rejected.load();
  s.dropped_unanswerable = stats->dropped_unanswerable.load();
  for (int r = 1; r < int(RejectReason::kCount); ++r) {
    s.reject_reasons.push_back(reject_reason_name(RejectReason(r)));
    s.reject_counts.push_back(stats->reject_count(RejectReason(r)));
  }
  for (const auto& [name, count] : c.extra_counts) {
    s.reject_reasons.push_back(name);
    s.reject_counts.push_back(count);
  }
  s.n_reject_reasons = int32_t(s.reject_reasons.size());
  const LatencyPercentiles p = c.latency ? *c.latency : stats->take_latency_period();
  s.latency_p50_us = p.p50_us;
  s.latency_p90_us = p.p90_us;
  s.latency_p99_us = p.p99_us;
  s.latency_max_us = p.max_us;
  s.recv_buf_requested = int32_t(c.recv_buf_requested);
  s.recv_buf_granted = int32_t(c.recv_buf_granted);
  if (c.model) {
    const CostModel& cost = c.model->cost();
    // As admission predicts it now: calibration times the load learned while serving.
    s.cost_seconds_per_step = c.model->tracker().time_scale() *
        (cost.per_step_s + cost.per_sample_s * c.model->request_limits().max_mc_samples);
    s.cost_calibration_samples = c.model->request_limits().max_mc_samples;
  } else {
    s.cost_seconds_per_step = 0;
    s.cost_calibration_samples = 0;
  }
  s.daemon_id = stats->daemon_id;
  s.request_channel = c.request_channel;
  s.membership = int16_t(c.membership);
  s.status_period_us = c.status_period_us;
  const RequestLimits limits = c.model ? c.model->request_limits() : RequestLimits();
  s.n_x = limits.n_x;
  s.n_u = limits.n_u;
  s.max_horizon = limits.max_horizon;
  s.max_components = limits.max_components;
  s.max_mc_samples = limits.max_mc_samples;
  s.group_size = c.group_size;
  s.not_owner = stats->not_owner.load();
  s.statuses_ignored = stats->statuses_ignored.load();
  std::vector<uint8_t> bytes(size_t(s.getEncodedSize()));
  s.encode(bytes.data(), 0, int(bytes.size()));
  return bytes;
}

}  // namespace hgpd
