// cross_entropy.hpp - the cross-entropy method's search distribution: a Gaussian with a
// diagonal covariance over theta, sampled for each population and refitted to its elite.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace hgpd {

class CrossEntropySearch {
 public:
  CrossEntropySearch(std::vector<double> mean, std::vector<double> sd, uint64_t seed)
      : mean_(std::move(mean)), sd_(sd), initial_sd_(std::move(sd)), rng_(seed) {}

  // One draw from N(mean, diag(sd^2)).
  std::vector<double> sample();
  // Mean and sd of the elite (the `elite` lowest costs of the population); each sd floored
  // at min_fraction of its initial value so the search never freezes a dimension.
  void refit(const std::vector<std::vector<double>>& population, const std::vector<double>& costs, int elite,
             double min_fraction);

  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& sd() const { return sd_; }

 private:
  std::vector<double> mean_, sd_, initial_sd_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

// Indices of costs in increasing order.
std::vector<int> cost_order(const std::vector<double>& costs);

}  // namespace hgpd
