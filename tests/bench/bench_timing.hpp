// bench_timing.hpp - how hgp-bench turns repeated measurements into figures: the fastest and
// the median of timed repetitions after a warm-up, and nearest-rank percentiles.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <vector>

namespace hgp_bench {

struct Timing {
  double fastest = 0, median = 0;  // seconds per repetition
};

// The fastest is the cost of the code; the median says how noisy the machine was.
template <class Body>
Timing time_repetitions(int repetitions, Body body) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> t(static_cast<size_t>(std::max(1, repetitions)));
  for (int w = 0; w < 10; ++w) body();  // warm-up: caches, first-call statics
  for (double& seconds : t) {
    const auto start = Clock::now();
    body();
    seconds = std::chrono::duration<double>(Clock::now() - start).count();
  }
  std::sort(t.begin(), t.end());
  return Timing{t.front(), t[t.size() / 2]};
}

// The nearest-rank q-quantile (q in (0, 1]) of v; NaN for no values.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t rank = size_t(std::max(1.0, std::ceil(q * double(v.size()))));
  return v[std::min(v.size(), rank) - 1];
}

// The smallest of v (the code's cost where a shared machine slows some repeats); NaN for none.
inline double fastest(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::min_element(v.begin(), v.end());
}

}  // namespace hgp_bench
