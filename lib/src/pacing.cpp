// pacing.cpp - Pacer: when to take the next rung of the ladder. Why the estimate is made
// the way it is (the figures are in BENCHMARKS.md, "Pacing"):
// - time per propagation is thread CPU time, the median over the rung's last kWindow
//   steps, so one stalled step does not decide and a machine that got slower does;
// - it becomes wall time through the share of the core this thread had since the rollout
//   began (a neighbour's turns are gaps between steps that per-step times never show);
//   a gap counts up to kLongestSliceNs;
// - the first kWarmUpSteps steps are not measured, and each new rung is measured for a
//   step before the next.
#include "pacing.hpp"

#include <algorithm>

#include "hgp/clock.hpp"

namespace hgp {

void Pacer::start(int64_t now_ns, int horizon, int64_t deadline_ns, int min_mc_samples) {
  *this = Pacer();
  on_ = deadline_ns > 0 && min_mc_samples > 0;
  horizon_ = horizon;
  deadline_ns_ = deadline_ns;
  min_mc_samples_ = min_mc_samples;
  last_step_ns_ = now_ns;
  if (on_) last_step_cpu_ns_ = thread_cpu_ns();
}

bool Pacer::after_step(int done, int64_t now, int64_t propagations, int segments_max, hgp_rung* rung) {
  if (!on_) return false;
  const int64_t cpu_now = thread_cpu_ns();
  const int64_t wall_step = now - last_step_ns_, cpu_step = cpu_now - last_step_cpu_ns_;
  const int64_t in_step = propagations - last_step_propagations_;
  const double rate = double(cpu_step) / double(in_step > 0 ? in_step : 1);
  const int64_t off_cpu = wall_step - cpu_step;
  cpu_so_far_ns_ += cpu_step;
  off_cpu_so_far_ns_ += off_cpu < 0 ? 0 : off_cpu < kLongestSliceNs ? off_cpu : kLongestSliceNs;
  last_step_ns_ = now;
  last_step_cpu_ns_ = cpu_now;
  last_step_propagations_ = propagations;
  if (done <= kWarmUpSteps) {
    rung_start_step_ = done;
    return false;
  }
  const int measured = done - rung_start_step_, left = horizon_ - done;
  step_rate_ns_[(measured - 1) % kWindow] = rate;
  if (left <= 0) return false;
  const int window = measured < kWindow ? measured : kWindow;
  double sorted[kWindow];
  std::copy(step_rate_ns_, step_rate_ns_ + window, sorted);
  std::sort(sorted, sorted + window);  // <= 8 values, in place
  const double cpu_per_propagation_ns =
      window % 2 == 1 ? sorted[window / 2] : 0.5 * (sorted[window / 2 - 1] + sorted[window / 2]);
  const double counted_wall_ns = double(cpu_so_far_ns_ + off_cpu_so_far_ns_);
  double share = counted_wall_ns > 0 ? double(cpu_so_far_ns_) / counted_wall_ns : 1.0;
  share = share < 0.05 ? 0.05 : share;
  const double per_propagation_ns = cpu_per_propagation_ns / share;
  // One propagation per component for as many components as the mixture has had at its
  // largest: pruning keeps a step light until a split brings components back.
  if (double(now) + per_propagation_ns * segments_max * left <= double(deadline_ns_)) return false;
  if (!hgp_rung_next(rung, min_mc_samples_, rung)) return false;  // the deadline check decides
  if (paced_at_step_ == 0) paced_at_step_ = done + 1;
  rung_start_step_ = done;
  return true;
}

}  // namespace hgp
