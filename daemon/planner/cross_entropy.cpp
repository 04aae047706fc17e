// cross_entropy.cpp - sampling and refitting the CEM's search distribution.
#include "cross_entropy.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace hgpd {

std::vector<double> CrossEntropySearch::sample() {
  std::vector<double> theta(mean_.size());
  for (size_t j = 0; j < theta.size(); ++j) theta[j] = mean_[j] + sd_[j] * normal_(rng_);
  return theta;
}

std::vector<int> cost_order(const std::vector<double>& costs) {
  std::vector<int> order(costs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return costs[size_t(a)] < costs[size_t(b)]; });
  return order;
}

void CrossEntropySearch::refit(const std::vector<std::vector<double>>& population, const std::vector<double>& costs,
                               int elite, double min_fraction) {
  const std::vector<int> order = cost_order(costs);
  for (size_t j = 0; j < mean_.size(); ++j) {
    double sum = 0, sum2 = 0;
    for (int e = 0; e < elite; ++e) sum += population[size_t(order[size_t(e)])][j];
    const double mu = sum / elite;
    for (int e = 0; e < elite; ++e) {
      const double d = population[size_t(order[size_t(e)])][j] - mu;
      sum2 += d * d;
    }
    mean_[j] = mu;
    sd_[j] = std::max(min_fraction * initial_sd_[j], std::sqrt(sum2 / elite));
  }
}

}  // namespace hgpd
