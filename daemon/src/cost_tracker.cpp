#include "cost_tracker.hpp"

#include <algorithm>
#include <cmath>

namespace hgpd {

CostTracker::CostTracker(int max_components, int n_modes)
    : max_components_(std::max(1, max_components)),
      occupancy_(new std::atomic<double>[size_t(std::max(1, max_components))]) {
  for (int cap = 1; cap <= max_components_; ++cap)
    occupancy_[size_t(cap - 1)].store(double(std::min(cap, std::max(1, n_modes))));
}

double CostTracker::occupancy(int cap) const {
  cap = std::min(std::max(cap, 1), max_components_);
  return occupancy_[size_t(cap - 1)].load(std::memory_order_relaxed);
}

namespace {
// How much of what was learned by the record at last_ns still holds at now_ns.
double kept_since(int64_t last_ns, int64_t now_ns) {
  const double idle_s = last_ns > 0 && now_ns > last_ns ? double(now_ns - last_ns) * 1e-9 : 0.0;
  return std::exp(-idle_s / CostTracker::kRelaxSeconds);
}
}  // namespace

double CostTracker::planning_scale(int64_t now_ns, double margin) const {
  const double keep = kept_since(last_record_ns_.load(std::memory_order_relaxed), now_ns);
  const double scale = 1 + (time_scale() - 1) * keep;
  return scale * (1 + margin * spread() * keep);
}

void CostTracker::record(int cap, int steps, double segment_steps, double estimated_s,
                         double measured_s, int64_t now_ns) {
  if (steps < 1 || !(estimated_s > 0) || !(measured_s > 0)) return;
  cap = std::min(std::max(cap, 1), max_components_);
  std::atomic<double>& occupancy = occupancy_[size_t(cap - 1)];
  const double alive = std::min(double(cap), std::max(1.0, segment_steps / steps));
  occupancy.store((1 - kWeight) * occupancy.load(std::memory_order_relaxed) + kWeight * alive,
                  std::memory_order_relaxed);
  // Continue from the relaxed values (what admission has been planning with).
  const double keep = kept_since(last_record_ns_.exchange(now_ns, std::memory_order_relaxed), now_ns);
  const double scale = 1 + (scale_.load(std::memory_order_relaxed) - 1) * keep;
  const double ratio = std::min(kMaxRatio * scale, std::max(kMinRatio * scale, measured_s / estimated_s));
  scale_.store((1 - kWeight) * scale + kWeight * ratio, std::memory_order_relaxed);
  const double deviation = std::fabs(ratio - scale) / scale;
  spread_.store((1 - kSpreadWeight) * spread_.load(std::memory_order_relaxed) * keep +
                    kSpreadWeight * deviation,
                std::memory_order_relaxed);
}

}  // namespace hgpd
