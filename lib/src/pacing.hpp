// pacing.hpp - keeping a rollout's deadline by making its remaining steps cheaper
// (hgp_rollout_request.pace_min_mc_samples): after each step, when the rest of the
// horizon at the recent time per propagation would not be done by the deadline, the
// rollout goes one rung down the degradation ladder (hgp_rung_next). The rollout itself
// (rollout.cpp) only reports its progress and takes the rung it is given.
#pragma once

#include <cstdint>

#include "hgp/hgp.h"

namespace hgp {

class Pacer {
 public:
  // Off unless deadline_ns > 0 and min_mc_samples > 0. Reads the thread's CPU clock only
  // when on.
  void start(int64_t now_ns, int horizon, int64_t deadline_ns, int min_mc_samples);
  bool on() const { return on_; }

  // After `done` steps at `now_ns`, `propagations` (one component's UT through one GP, the
  // unit of a step's work) done so far, the mixture at most `segments_max` components
  // large so far: true when *rung was made one cheaper.
  bool after_step(int done, int64_t now_ns, int64_t propagations, int segments_max, hgp_rung* rung);

  // First step run cheaper (1..horizon); 0 = none.
  int paced_at_step() const { return paced_at_step_; }

 private:
  static constexpr int kWindow = 8;       // steps of a rung whose median rate decides
  static constexpr int kWarmUpSteps = 4;  // first steps, on cold caches, not measured
  static constexpr int64_t kLongestSliceNs = 24000000;  // longest CFS slice: longer is a stall
  bool on_ = false;
  int horizon_ = 0, min_mc_samples_ = 0;
  int64_t deadline_ns_ = 0;
  int64_t last_step_ns_ = 0, last_step_cpu_ns_ = 0, last_step_propagations_ = 0;
  int64_t cpu_so_far_ns_ = 0, off_cpu_so_far_ns_ = 0;
  double step_rate_ns_[kWindow] = {};
  int rung_start_step_ = 0, paced_at_step_ = 0;
};

}  // namespace hgp
