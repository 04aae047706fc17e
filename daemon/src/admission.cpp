#include "admission.hpp"

#include <algorithm>
#include <cstdio>

#include "propagation.hpp"

namespace hgpd {

namespace {
// Components a request with this cap keeps alive per step on average.
double expected_components(const AdmissionInput& in, int cap) {
  const double bound = double(std::min(cap, std::max(1, in.n_modes)));
  return in.tracker ? std::min(bound, in.tracker->occupancy(cap)) : bound;
}
}  // namespace

Admission admit(const CostModel& cost, const AdmissionInput& in) {
  Admission a;
  // A batch runs its candidates one after another at one rung.
  auto rollout_s = [&](double components, int samples, int32_t propagation) {
    return double(std::max(1, in.candidates)) * cost.rollout_s(in.horizon, components, samples, propagation);
  };
  const double scale = in.tracker ? in.tracker->planning_scale(in.now_ns) : 1.0;
  hgp_rung rung{in.mc_samples, in.propagation, in.components, 0};
  auto predict = [&]() {
    a.estimated_s = rollout_s(expected_components(in, rung.max_segments), rung.mc_samples,
                              rung.variance_at_centre);
    a.predicted_s = scale * a.estimated_s;
    return a.predicted_s;
  };
  auto take = [&]() {
    a.mc_samples = rung.mc_samples;
    a.components = rung.max_segments;
    a.propagation = rung.variance_at_centre;
  };
  take();
  const int mc_floor = std::min(in.min_mc_samples, in.mc_samples);
  if (in.exact) {
    // Exact-or-refuse: the asked-for rung, planned with the margin a paced request keeps
    // for its cheapest rung, since nothing can make this one cheaper once it runs.
    const double exact_s =
        (in.tracker ? in.tracker->planning_scale(in.now_ns, CostTracker::kCheapestRungMargin) : 1.0) *
        rollout_s(expected_components(in, rung.max_segments), rung.mc_samples, rung.variance_at_centre);
    predict();
    if (exact_s <= in.budget_s) return a;
    a.decision = Admission::kRefuse;
    std::snprintf(a.message, sizeof(a.message),
                  "exact request cannot meet its deadline: mc_samples %d, %d components, %s "
                  "propagation need %.0f us with room for a slow one; %.0f us left",
                  a.mc_samples, a.components, propagation_name(a.propagation), exact_s * 1e6,
                  std::max(0.0, in.budget_s) * 1e6);
    return a;
  }
  // Room to pace: the cheapest rung, planned for kCheapestRungMargin deviations, must fit
  // (cost_tracker.hpp); otherwise a slow rollout could only end truncated.
  hgp_rung cheapest = rung;
  while (hgp_rung_next(&cheapest, mc_floor, &cheapest)) {
  }
  const double cheapest_s =
      (in.tracker ? in.tracker->planning_scale(in.now_ns, CostTracker::kCheapestRungMargin) : 1.0) *
      rollout_s(expected_components(in, cheapest.max_segments), cheapest.mc_samples,
                cheapest.variance_at_centre);
  if (cheapest_s > in.budget_s) {
    a.decision = Admission::kRefuse;
    std::snprintf(a.message, sizeof(a.message),
                  "deadline cannot be met: the cheapest rollout (mc_samples %d, 1 component, %s "
                  "propagation) needs %.0f us with room for a slow one; %.0f us left",
                  mc_floor, propagation_name(cheapest.variance_at_centre), cheapest_s * 1e6,
                  std::max(0.0, in.budget_s) * 1e6);
    return a;
  }
  if (predict() <= in.budget_s) return a;
  // Down the library's ladder (hgp_rung_next), the rung pacing would take too.
  while (predict() > in.budget_s && hgp_rung_next(&rung, mc_floor, &rung)) {
  }
  take();
  if (a.predicted_s <= in.budget_s) {
    a.decision = Admission::kDegraded;
    std::snprintf(a.message, sizeof(a.message),
                  "degraded to meet the deadline: mc_samples %d -> %d, components %d -> %d%s%s "
                  "(estimated %.0f us of %.0f us left)",
                  in.mc_samples, a.mc_samples, in.components, a.components,
                  a.propagation != in.propagation ? ", propagation " : "",
                  a.propagation != in.propagation ? propagation_name(a.propagation) : "",
                  a.predicted_s * 1e6, in.budget_s * 1e6);
    return a;
  }
  a.decision = Admission::kRefuse;
  std::snprintf(a.message, sizeof(a.message),
                "deadline cannot be met: estimated %.0f us at mc_samples %d, components %d, "
                "%s propagation; %.0f us left",
                a.predicted_s * 1e6, a.mc_samples, a.components, propagation_name(a.propagation),
                std::max(0.0, in.budget_s) * 1e6);
  return a;
}

}  // namespace hgpd
