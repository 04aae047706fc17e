// admission.hpp - the bounded-latency decision for one request: run it as asked, run it
// degraded so the cost model says it meets its deadline, or refuse it as overloaded. The
// rungs are the library's degradation ladder (hgp_rung_next: guard samples halved to the
// floor, then the GP variance at the UT centre, then the components halved; BENCHMARKS.md
// section 4 measures what each costs in accuracy), from the propagation asked for: a
// linearised request stays linearised. The
// rollout still gets the deadline and paces itself down the same ladder when it runs
// slow, so a request is refused unless even the cheapest rung would fit with a wide margin
// (CostTracker::kCheapestRungMargin); a wrong estimate ends as "deadline truncated", never
// as a silent late reply.
#pragma once

#include <cstdint>

#include "cost_model.hpp"
#include "cost_tracker.hpp"

namespace hgpd {

struct AdmissionInput {
  int horizon = 0;
  int mc_samples = 0;        // asked for (already defaulted)
  int components = 0;        // asked for (already defaulted)
  int32_t propagation = HGP_PROPAGATE_UNSCENTED;  // asked for (hgp_propagation)
  int min_mc_samples = 1;    // degrading stops here (or at mc_samples if smaller)
  int n_modes = 1;           // components alive per step never exceed the modes
  bool exact = false;        // exact-or-refuse: the asked-for rung or kRefuse, never degraded
  int candidates = 1;        // rollouts of a batch request, one after another
  double budget_s = 0;       // time left until the deadline, minus publishing
  const CostTracker* tracker = nullptr;  // learned load and occupancy; nullptr = calibration only
  int64_t now_ns = 0;        // CLOCK_MONOTONIC at admission (the tracker's relaxation)
};

struct Admission {
  enum Decision { kRun, kDegraded, kRefuse } decision = kRun;
  int mc_samples = 0;
  int components = 0;
  int32_t propagation = HGP_PROPAGATE_UNSCENTED;
  double predicted_s = 0;    // estimate scaled by the tracker's planning scale
  double estimated_s = 0;    // the same, unscaled (what CostTracker::record compares with)
  char message[224] = {0};   // why, for kDegraded and kRefuse
};

Admission admit(const CostModel& cost, const AdmissionInput& input);

}  // namespace hgpd
