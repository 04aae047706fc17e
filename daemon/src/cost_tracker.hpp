// cost_tracker.hpp - what serving teaches the cost model. The start-up calibration times
// one synthetic request with one component on whatever load the machine had then; two
// things it cannot know are learned from every rollout served:
//  - time_scale: measured wall time over the calibrated estimate of the work actually done
//    (the segment-steps the rollout really ran), smoothed; it follows the machine's load
//    and the gap between the calibration request and real ones;
//  - spread: the smoothed relative deviation of that ratio from time_scale (how much one
//    rollout's time varies on this machine now);
//  - occupancy(cap): components alive per step on average under a cap (the arm model
//    keeps ~2 of 4 alive, a cap of 1 keeps exactly 1), smoothed per cap.
// Admission plans with planning_scale(now) = time_scale x (1 + kSpreadMargin spread) times
// the calibrated cost at occupancy(cap) components: a rollout that takes its typical time
// plus kSpreadMargin typical deviations still meets the deadline. A refused request teaches nothing, so a
// learned slowdown would refuse forever once it priced the cheapest rollout out; instead
// the learned scale and spread relax back toward the calibration (kRelaxSeconds) while no
// rollout is recorded, until one is admitted and measured again.
// Lock-free: workers record concurrently (a lost update only delays the smoothing);
// nothing allocates after construction.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "cost_model.hpp"

namespace hgpd {

class CostTracker {
 public:
  // Caps 1..max_components; a model with n_modes modes never keeps more than n_modes alive.
  CostTracker(int max_components, int n_modes);

  double time_scale() const { return scale_.load(std::memory_order_relaxed); }
  double spread() const { return spread_.load(std::memory_order_relaxed); }
  // now_ns: CLOCK_MONOTONIC (hgpd's monotonic_ns), for the relaxation.
  // margin: typical deviations to plan for (kSpreadMargin, or kCheapestRungMargin).
  double planning_scale(int64_t now_ns, double margin = kSpreadMargin) const;
  double occupancy(int cap) const;
  // A served rollout: `cap` components allowed, `steps` steps run with `segment_steps`
  // components summed over them, and how long it took against the cost model's estimate
  // of that work (`estimated_s`, unscaled).
  void record(int cap, int steps, double segment_steps, double estimated_s, double measured_s,
              int64_t now_ns);

  // Smoothing weights of each new rollout (scale and occupancy; spread), and the range one
  // rollout may move the scale by: a single preempted rollout must not make the daemon
  // refuse everything.
  static constexpr double kWeight = 0.1, kSpreadWeight = 0.05;
  static constexpr double kMinRatio = 0.5, kMaxRatio = 2.0;
  // e-folding time of the relaxation toward the calibration without new measurements.
  static constexpr double kRelaxSeconds = 1.0;
  // Typical deviations planned for. 1 since rollouts keep pace with their deadline (a slow
  // one cheapens its later steps instead of stopping short): 6 runs of arm D40 at 4 x 20 Hz
  // gave as many misses as with 3 (16 vs 13 of 3840, within run-to-run noise) and 3169
  // instead of 2251 replies at 2 components (BENCHMARKS.md section 5).
  static constexpr double kSpreadMargin = 1.0;
  // Pacing's net ends at the cheapest rung (floor samples, centre variance, 1 component):
  // a request is admitted only if a rollout at that rung, kCheapestRungMargin typical
  // deviations slow, would still be done in time. Below that a slow rollout is truncated,
  // and a truncated reply is as much a miss as a late one; a refusal is not.
  static constexpr double kCheapestRungMargin = 3.0;

 private:
  int max_components_;
  std::atomic<double> scale_{1.0};
  std::atomic<double> spread_{0.0};
  std::atomic<int64_t> last_record_ns_{0};
  std::unique_ptr<std::atomic<double>[]> occupancy_;  // [cap - 1]
};

}  // namespace hgpd
