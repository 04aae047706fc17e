// Tests of calibration_metrics: the CRPS against its closed forms (N(0,1) at 0, Gneiting and
// Raftery's single-Gaussian formula) and a mixture's against Monte Carlo; quantiles by bisection
// against the Gaussian's and against the mixture CDF; coverage and PIT at hand-placed outcomes
// (exact) and for outcomes drawn from the prediction itself (nominal within Monte Carlo error,
// PIT uniform); pooling over seeds; the checks of score_calibration.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "calibration_metrics.hpp"
#include "small_matrices.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using hgp::GaussianMixture;
using hgp::MarginalMixture;

using hgp_test::mat2;
using hgp_test::vec;

namespace {

MarginalMixture one_d(std::vector<double> w, std::vector<double> mu, std::vector<double> sd) {
  MarginalMixture m;
  m.weight = w;
  m.mean = mu;
  m.sd = sd;
  return m;
}

// A bimodal 2-D mixture with correlated components (the marginal must use the diagonal only).
GaussianMixture bimodal() {
  GaussianMixture mix;
  mix.add(0.3, 0, vec({0.0, 1.0}), mat2(0.04, 0.015, 0.015, 0.09));
  mix.add(0.7, 1, vec({2.0, -1.0}), mat2(0.25, -0.1, -0.1, 0.16));
  return mix;
}

// `trials` trials of H + 1 rows, row t drawn from steps[t] (row 0 from steps[0]).
hgp::TrialSet draws(const std::vector<GaussianMixture>& steps, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  hgp::TrialSet set;
  set.n_x = steps[0].dim;
  set.n_u = 1;
  for (int r = 0; r < trials; ++r) {
    hgp::Trial trial;
    trial.id = r;
    trial.X.resize(steps.size(), set.n_x);
    trial.U = Eigen::MatrixXd::Zero(steps.size(), 1);
    for (size_t t = 0; t < steps.size(); ++t) {
      const GaussianMixture& m = steps[t];
      double u = uniform(rng), acc = 0;
      int k = 0;
      for (; k + 1 < m.size(); ++k) {
        acc += m.weight[k];
        if (u < acc) break;
      }
      const Eigen::MatrixXd l = m.cov[k].llt().matrixL();
      Eigen::VectorXd z(set.n_x);
      for (int i = 0; i < set.n_x; ++i) z[i] = normal(rng);
      trial.X.row(t) = (m.mean[k] + l * z).transpose();
    }
    set.trials.push_back(trial);
  }
  return set;
}

}  // namespace

TEST_CASE("the CRPS of N(0,1) at 0 is (sqrt 2 - 1) / sqrt pi", "[trainer][calibration]") {
  const MarginalMixture m = one_d({1.0}, {0.0}, {1.0});
  CHECK_THAT(hgp::mixture_crps(m, 0.0), WithinAbs((std::sqrt(2.0) - 1) / std::sqrt(M_PI), 1e-15));
}

TEST_CASE("a single Gaussian's CRPS is Gneiting and Raftery's closed form", "[trainer][calibration]") {
  // CRPS(N(mu, s^2), y) = s [z (2 Phi(z) - 1) + 2 phi(z) - 1 / sqrt(pi)], z = (y - mu) / s.
  for (double y : {-3.0, -0.4, 0.0, 1.7, 6.0}) {
    const double mu = 0.5, s = 1.3, z = (y - mu) / s;
    const double phi = std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
    const double expected = s * (z * (2 * hgp::normal_cdf(z) - 1) + 2 * phi - 1 / std::sqrt(M_PI));
    CHECK_THAT(hgp::mixture_crps(one_d({1.0}, {mu}, {s}), y), WithinAbs(expected, 1e-13));
  }
  // A point mass: the absolute error.
  CHECK_THAT(hgp::mixture_crps(one_d({1.0}, {2.0}, {0.0}), -1.0), WithinAbs(3.0, 1e-15));
}

TEST_CASE("a mixture's closed-form CRPS matches E|X - y| - E|X - X'| / 2 by Monte Carlo", "[trainer][calibration]") {
  const MarginalMixture m = one_d({0.2, 0.5, 0.3}, {-1.0, 0.5, 3.0}, {0.3, 1.0, 0.5});
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto sample = [&] {
    const double u = uniform(rng);
    const int k = u < 0.2 ? 0 : (u < 0.7 ? 1 : 2);
    return m.mean[k] + m.sd[k] * normal(rng);
  };
  const int n = 400000;
  for (double y : {-1.2, 0.9, 4.0}) {
    double a = 0, b = 0;
    for (int i = 0; i < n; ++i) {
      const double x = sample(), x2 = sample();
      a += std::fabs(x - y);
      b += std::fabs(x - x2);
    }
    const double mc = a / n - 0.5 * b / n;
    // The MC standard error is ~2e-3 here (|X - y| and |X - X'| have std ~ 1.5).
    CHECK_THAT(hgp::mixture_crps(m, y), WithinAbs(mc, 1e-2));
  }
}

TEST_CASE("E|N(mu, s^2)| has its closed form and limits", "[trainer][calibration]") {
  CHECK_THAT(hgp::expected_abs_normal(0.0, 2.0), WithinAbs(2 * std::sqrt(2 / M_PI), 1e-15));
  CHECK_THAT(hgp::expected_abs_normal(-40.0, 1.0), WithinAbs(40.0, 1e-12));
  CHECK_THAT(hgp::expected_abs_normal(-3.0, 0.0), WithinAbs(3.0, 0));
}

TEST_CASE("central intervals by bisection: a Gaussian's are mu +- k sigma; a mixture's hold p", "[trainer][calibration]") {
  const MarginalMixture g = one_d({1.0}, {1.5}, {0.2});
  for (int l = 0; l < hgp::kSigmaLevelCount; ++l) {
    const auto [lo, hi] = hgp::central_interval(g, hgp::kSigmaLevels[l]);
    CHECK_THAT(lo, WithinAbs(1.5 - (l + 1) * 0.2, 1e-10));
    CHECK_THAT(hi, WithinAbs(1.5 + (l + 1) * 0.2, 1e-10));
  }
  CHECK_THAT(hgp::kSigmaLevels[1], WithinAbs(0.9544997361036416, 1e-15));
  const MarginalMixture m = one_d({0.3, 0.7}, {0.0, 2.0}, {0.2, 0.5});
  for (double p : {0.1, 0.6827, 0.9545, 0.9973}) {
    const auto [lo, hi] = hgp::central_interval(m, p);
    CHECK_THAT(hgp::mixture_cdf(m, lo), WithinAbs(0.5 * (1 - p), 1e-12));
    CHECK_THAT(hgp::mixture_cdf(m, hi), WithinAbs(0.5 * (1 + p), 1e-12));
  }
  // Not the moment-matched Gaussian: its 1-sigma interval is mean +- sd of the mixture.
  const double mean = 0.7 * 2.0, var = 0.3 * 0.04 + 0.7 * 0.25 + 0.3 * 0.7 * 4.0;
  const auto [lo, hi] = hgp::central_interval(m, hgp::kSigmaLevels[0]);
  CHECK(std::fabs(lo - (mean - std::sqrt(var))) > 0.05);
  CHECK(hi < mean + std::sqrt(var));
}

TEST_CASE("marginals take the diagonal, drop weight-0 components and renormalise", "[trainer][calibration]") {
  GaussianMixture mix = bimodal();
  mix.add(0.0, 2, vec({100.0, 100.0}), mat2(1, 0, 0, 1));
  const MarginalMixture m = hgp::marginal_mixture(mix, 1);
  REQUIRE(m.weight.size() == 2);
  CHECK_THAT(m.weight[0], WithinAbs(0.3, 1e-15));
  CHECK_THAT(m.sd[0], WithinAbs(0.3, 1e-15));
  CHECK_THAT(m.sd[1], WithinAbs(0.4, 1e-15));
  CHECK_THAT(m.mean[1], WithinAbs(-1.0, 0));
}

TEST_CASE("hand-placed outcomes give exact coverage, PIT and CRPS", "[trainer][calibration]") {
  // Every step N([0, 0], I); trial r sits at x = (k_r, -k_r) sigma with k = 0.5, 1.5, 2.5, 3.5.
  GaussianMixture g;
  g.add(1.0, 0, vec({0, 0}), mat2(1, 0, 0, 1));
  const std::vector<GaussianMixture> steps(4, g);
  hgp::TrialSet test;
  test.n_x = 2;
  test.n_u = 1;
  const double k[4] = {0.5, 1.5, 2.5, 3.5};
  for (int r = 0; r < 4; ++r) {
    hgp::Trial t;
    t.id = r;
    t.X = Eigen::MatrixXd(4, 2);
    t.X.col(0).setConstant(k[r]);
    t.X.col(1).setConstant(-k[r]);
    t.U = Eigen::MatrixXd::Zero(4, 1);
    test.trials.push_back(t);
  }
  hgp::CalibrationScores s;
  std::string error;
  REQUIRE(hgp::score_calibration(steps, test, &s, &error));
  CHECK(s.horizon == 3);
  CHECK(s.coverage(0) == 0.25);  // only 0.5 sigma inside 1 sigma
  CHECK(s.coverage(1) == 0.5);
  CHECK(s.coverage(2) == 0.75);
  CHECK(s.coverage(1, 0) == 0.5);
  CHECK_THAT(s.pit[0](2, 1), WithinAbs(hgp::normal_cdf(2.5), 1e-15));
  CHECK_THAT(s.pit[1](2, 1), WithinAbs(hgp::normal_cdf(-2.5), 1e-15));
  const std::vector<double> h = s.pit_histogram(10);
  // PIT of +-0.5, 1.5, 2.5, 3.5 sigma: bins 6 and 3, 9 and 0 (three times), one each of 8 trials.
  CHECK(h[0] == 0.375);
  CHECK(h[9] == 0.375);
  CHECK(h[3] == 0.125);
  CHECK(h[6] == 0.125);
  CHECK_THAT(s.coverage_from_pit(hgp::kSigmaLevels[1]), WithinAbs(s.coverage(1), 0));
  const double crps_sum = [&] {
    double c = 0;
    for (double x : k) c += hgp::mixture_crps(one_d({1}, {0}, {1}), x);
    return c;
  }();
  CHECK_THAT(s.crps_mean(), WithinRel(crps_sum / 4, 1e-14));
}

TEST_CASE("outcomes drawn from the prediction itself: nominal coverage, uniform PIT", "[trainer][calibration]") {
  // 4 steps of a correlated bimodal mixture (shifted per step), 1000 trials: 8000 values per level.
  std::vector<GaussianMixture> steps;
  for (int t = 0; t < 5; ++t) {
    GaussianMixture m = bimodal();
    for (auto& mu : m.mean) mu.array() += 0.3 * t;
    steps.push_back(m);
  }
  const hgp::TrialSet test = draws(steps, 1000, 11);
  hgp::CalibrationScores s;
  std::string error;
  REQUIRE(hgp::score_calibration(steps, test, &s, &error));
  const double n = 2.0 * 1000 * 4;
  for (int l = 0; l < hgp::kSigmaLevelCount; ++l) {
    const double p = hgp::kSigmaLevels[l], se = std::sqrt(p * (1 - p) / n);
    CHECK_THAT(s.coverage(l), WithinAbs(p, 4 * se + 1e-9));
  }
  for (double f : s.pit_histogram(10)) CHECK_THAT(f, WithinAbs(0.1, 4 * std::sqrt(0.09 / n)));
  // A prediction half as wide covers far less: the check above can fail.
  std::vector<GaussianMixture> narrow = steps;
  for (auto& m : narrow)
    for (auto& c : m.cov) c *= 0.25;
  hgp::CalibrationScores t;
  REQUIRE(hgp::score_calibration(narrow, test, &t, &error));
  CHECK(t.coverage(1) < 0.80);
  CHECK(t.crps_mean() > s.crps_mean());
}

TEST_CASE("pooling seeds appends columns; score_calibration refuses bad shapes", "[trainer][calibration]") {
  std::vector<GaussianMixture> steps(3, bimodal());
  const hgp::TrialSet test = draws(steps, 5, 3);
  hgp::CalibrationScores a, b;
  std::string error;
  REQUIRE(hgp::score_calibration(steps, test, &a, &error));
  std::vector<GaussianMixture> shifted = steps;
  for (auto& m : shifted)
    for (auto& mu : m.mean) mu.array() += 1.0;
  REQUIRE(hgp::score_calibration(shifted, test, &b, &error));
  const hgp::CalibrationScores p = hgp::pool_calibration({&a, &b});
  CHECK(p.horizon == 4);
  CHECK_THAT(p.crps_mean(), WithinRel(0.5 * (a.crps_mean() + b.crps_mean()), 1e-14));
  CHECK_THAT(p.coverage(1), WithinAbs(0.5 * (a.coverage(1) + b.coverage(1)), 1e-15));

  const std::vector<GaussianMixture> only_x0(1, bimodal());
  CHECK_FALSE(hgp::score_calibration(only_x0, test, &a, &error));
  CHECK(error == "a prediction needs p(x0) and at least one predicted step");
  const std::vector<GaussianMixture> long_steps(10, bimodal());
  CHECK_FALSE(hgp::score_calibration(long_steps, test, &a, &error));
  CHECK(error == "test trial 0 has 3 rows, the horizon needs 10");
  const nlohmann::json j = hgp::calibration_json(p);
  CHECK(j["coverage"].size() == 3);
  CHECK(j["coverage_per_dim"][1].size() == 2);
  CHECK(j["pit_histogram"].size() == 10);
  CHECK(j["curve"]["nominal"].size() == j["curve"]["observed"].size());
}
