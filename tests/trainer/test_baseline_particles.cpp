// Tests of baseline_particles: the median one-step variance that floors the per-step DPGMM,
// and a prediction where 2 of 50 particles form a collapsed component (issue 19: a test point
// outside it scored an NLL in the hundreds) that the floor bounds; the unfloored NLL stays in
// the JSON details.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "baseline_particles.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

hgp::Scenario scenario(int horizon) {
  const Eigen::MatrixXd K = Eigen::MatrixXd::Zero(1, 2);
  return hgp::make_time_invariant_scenario(Eigen::Vector2d(0, 0), Eigen::Matrix2d::Identity(), horizon, 0.05,
                                           K, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1) * 1e-2);
}

}  // namespace

TEST_CASE("propagate_particles reports the median one-step variance per step", "[trainer][baselines]") {
  // Dim 0: variance 1e-4 for particles 0..29, 9e-4 for 30..50; dim 1: 4e-4 (t + 1) at step t.
  const hgp::OneStepModel model = [](int t, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                     Eigen::MatrixXd* variance) {
    *mean = Eigen::MatrixXd::Zero(2, xu.cols());
    variance->resize(2, xu.cols());
    for (Eigen::Index p = 0; p < xu.cols(); ++p) {
      (*variance)(0, p) = p < 30 ? 1e-4 : 9e-4;
      (*variance)(1, p) = 4e-4 * (t + 1);
    }
  };
  Eigen::MatrixXd median;
  const auto particles = hgp::propagate_particles(model, scenario(3), 51, 5, &median);
  REQUIRE(median.rows() == 2);
  REQUIRE(median.cols() == 4);
  CHECK(median.col(0).isZero(0));
  for (int t = 1; t <= 3; ++t) {
    CHECK(median(0, t) == 1e-4);  // 30 of 51 at 1e-4: the 26th smallest is 1e-4
    CHECK_THAT(median(1, t), WithinRel(4e-4 * t, 1e-15));
  }
}

TEST_CASE("2 of 50 particles in a collapsed component: bounded NLL with the floor", "[trainer][baselines]") {
  // p(x_0) = N(0, diag(1, 1e-4)). Every particle moves with one-step variance 1e-4, except the
  // two with the largest x_0[0]: the model sends them to (10, 0) and is certain of their y
  // (variance 0 there), as a model that has learnt an exactly repeatable contact would. Their
  // DPGMM component then has var(y) ~1e-5 (reg_covar 1e-6 plus what leaks from the other
  // particles' soft responsibilities), and a test state 0.03 off in y scores
  // tens of nats; floored at the median one-step variance (1e-4) it is 3 sd away.
  hgp::BaselineInputs inputs;
  const Eigen::MatrixXd K = Eigen::MatrixXd::Zero(1, 2);
  inputs.scenario = hgp::make_time_invariant_scenario(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1e-4).asDiagonal(), 1,
                                                      0.05, K, Eigen::VectorXd::Zero(1),
                                                      Eigen::MatrixXd::Identity(1, 1) * 1e-2);
  inputs.train_checksum = "0x00000000";
  // The particles' x_0 do not depend on the model: find the two largest x_0[0] of seed 1.
  const hgp::OneStepModel still = [](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                     Eigen::MatrixXd* variance) {
    *mean = Eigen::MatrixXd::Zero(2, xu.cols());
    *variance = Eigen::MatrixXd::Constant(2, xu.cols(), 1e-4);
  };
  const auto start = hgp::propagate_particles(still, inputs.scenario, 50, 1);
  std::vector<double> x0;
  for (const auto& p : start) x0.push_back(p(0, 0));
  std::sort(x0.begin(), x0.end());
  const double threshold = 0.5 * (x0[47] + x0[48]);
  const hgp::OneStepModel jump = [threshold](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                             Eigen::MatrixXd* variance) {
    *mean = Eigen::MatrixXd::Zero(2, xu.cols());
    *variance = Eigen::MatrixXd::Constant(2, xu.cols(), 1e-4);
    for (Eigen::Index p = 0; p < xu.cols(); ++p)
      if (xu(0, p) > threshold) {
        mean->col(p) = Eigen::Vector2d(10, 0) - xu.col(p).head(2);
        (*variance)(1, p) = 0;
      }
  };
  const auto particles = hgp::propagate_particles(jump, inputs.scenario, 50, 1);
  double mid_x = 0;
  int jumped = 0;
  for (const auto& p : particles)
    if (p(1, 0) > 5) {
      mid_x += p(1, 0) / 2;
      ++jumped;
    }
  REQUIRE(jumped == 2);
  hgp::Trial trial;
  trial.X = Eigen::MatrixXd(2, 2);
  trial.X.row(0) << 0, 0;
  trial.X.row(1) << mid_x, 0.03;
  trial.U = Eigen::MatrixXd::Zero(2, 1);
  inputs.test.n_x = 2;
  inputs.test.n_u = 1;
  inputs.test.trials.push_back(trial);

  hgp::BaselinePredictionOptions options;  // 50 particles, kmax 5, floor on
  hgp::BaselineResult floored, raw;
  std::string error;
  REQUIRE(hgp::predict_and_score(jump, inputs, "test", "train", "test", "scenario", options, &floored, &error));
  options.covariance_floor = false;
  REQUIRE(hgp::predict_and_score(jump, inputs, "test", "train", "test", "scenario", options, &raw, &error));
  const double nll_raw = raw.report.runs[0].scores.nll_mean();
  const double nll_floored = floored.report.runs[0].scores.nll_mean();
  CHECK(nll_raw > 50);  // 66.8 here
  // Floored: y is 3 sd of N(0, >= 1e-4) away; x within the pair's spread; weight ~2/50:
  // -log(0.04) + log(2 pi) + 0.5 log(1e-4 var_x) + 4.5 + (x part) stays below 10.
  CHECK(nll_floored < 10);
  const nlohmann::json& floor = floored.report.details["dpgmm"]["covariance_floor"];
  CHECK(floor["components_floored"].get<int>() >= 1);
  CHECK_THAT(floor["nll_mean_without_floor"].get<double>(), WithinRel(nll_raw, 1e-12));
  CHECK(raw.report.details["dpgmm"]["covariance_floor"].is_null());
  // The calibration is scored on the same (floored) mixtures.
  CHECK(floored.report.runs[0].calibration.horizon == 1);
}
