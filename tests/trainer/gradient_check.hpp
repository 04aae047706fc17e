// gradient_check.hpp - an objective's analytic gradient against central differences.
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "gp_marginal_likelihood.hpp"

namespace hgp_test {

// The worst difference between the analytic gradient and central differences with `step`,
// relative to max(1, the largest gradient entry).
inline double gradient_check(hgp::GpObjective& objective, const Eigen::VectorXd& params, double step) {
  const int np = objective.NumParameters();
  Eigen::VectorXd analytic(np);
  double value = 0;
  REQUIRE(objective.Evaluate(params.data(), &value, analytic.data()));
  double worst = 0;
  const double scale = std::max(1.0, analytic.cwiseAbs().maxCoeff());
  for (int i = 0; i < np; ++i) {
    Eigen::VectorXd plus = params, minus = params;
    plus(i) += step;
    minus(i) -= step;
    double f_plus = 0, f_minus = 0;
    REQUIRE(objective.Evaluate(plus.data(), &f_plus, nullptr));
    REQUIRE(objective.Evaluate(minus.data(), &f_minus, nullptr));
    worst = std::max(worst, std::abs((f_plus - f_minus) / (2 * step) - analytic(i)) / scale);
  }
  return worst;
}

}  // namespace hgp_test
