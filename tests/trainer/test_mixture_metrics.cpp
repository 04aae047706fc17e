// Tests of mixture_metrics: Gaussian and mixture log densities against hand computations (full
// and diagonal covariances), stability far from every component, the most-likely component and
// the RMSE built on it, covariance repairs, and score_prediction's shapes and checks.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "mixture_metrics.hpp"
#include "small_matrices.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using hgp::CovarianceForm;
using hgp::GaussianMixture;
using hgp::MixtureDensity;

using hgp_test::mat2;
using hgp_test::vec;

namespace {

const double kLog2Pi = std::log(2 * M_PI);

Eigen::MatrixXd one_by_one(double v) { return Eigen::MatrixXd::Constant(1, 1, v); }

// One trial of T rows with every row equal to x.
hgp::TrialSet constant_trials(int trials, int rows, const Eigen::VectorXd& x) {
  hgp::TrialSet set;
  set.n_x = static_cast<int>(x.size());
  set.n_u = 1;
  for (int r = 0; r < trials; ++r) {
    hgp::Trial trial;
    trial.id = r;
    trial.X = x.transpose().replicate(rows, 1);
    trial.U = Eigen::MatrixXd::Zero(rows, 1);
    trial.F = Eigen::MatrixXd(rows, 0);
    set.trials.push_back(trial);
  }
  return set;
}

}  // namespace

TEST_CASE("one component is the Gaussian log density (hand computation)", "[trainer][metrics]") {
  // Sigma = [[2, .5], [.5, 1]]: det 1.75, Sigma^-1 = [[1, -.5], [-.5, 2]] / 1.75.
  // x - mu = (1, -1): maha = (1 + 1 + 2) / 1.75 = 4 / 1.75.
  const Eigen::VectorXd mu = vec({0.5, 2.0});
  const Eigen::MatrixXd sigma = mat2(2, 0.5, 0.5, 1);
  const Eigen::VectorXd x = vec({1.5, 1.0});
  const double full = -0.5 * (2 * kLog2Pi + std::log(1.75) + 4 / 1.75);
  // Diagonal: det 2, maha = 1/2 + 1/1.
  const double diag = -0.5 * (2 * kLog2Pi + std::log(2.0) + 1.5);
  CHECK_THAT(hgp::gaussian_log_density(x, mu, sigma, CovarianceForm::kFull), WithinAbs(full, 1e-12));
  CHECK_THAT(hgp::gaussian_log_density(x, mu, sigma, CovarianceForm::kDiagonal), WithinAbs(diag, 1e-12));
  CHECK_THAT(full, WithinAbs(-3.2605421, 1e-6));  // the numbers themselves, worked by hand
  CHECK_THAT(diag, WithinAbs(-2.9344507, 1e-6));

  GaussianMixture mix;
  mix.add(1.0, 0, mu, sigma);
  CHECK_THAT(MixtureDensity(mix, CovarianceForm::kFull).log_density(x), WithinAbs(full, 1e-12));
  CHECK_THAT(MixtureDensity(mix, CovarianceForm::kDiagonal).log_density(x), WithinAbs(diag, 1e-12));
}

TEST_CASE("two far-apart components: log-sum-exp stays finite and exact", "[trainer][metrics]") {
  GaussianMixture mix;
  mix.add(0.3, 0, vec({0.0}), one_by_one(1.0));
  mix.add(0.7, 1, vec({100.0}), one_by_one(1.0));
  const MixtureDensity density(mix, CovarianceForm::kFull);
  const double log_norm = -0.5 * kLog2Pi;
  // At a component's mean the other one contributes exp(-5000): nothing.
  CHECK_THAT(density.log_density(vec({100.0})), WithinAbs(std::log(0.7) + log_norm, 1e-12));
  CHECK_THAT(density.log_density(vec({0.0})), WithinAbs(std::log(0.3) + log_norm, 1e-12));
  // Halfway both are exp(-1250) (underflows to 0 in a plain sum): 0.3 + 0.7 = 1.
  CHECK_THAT(density.log_density(vec({50.0})), WithinAbs(-1250.0 + log_norm, 1e-9));
  // Far beyond both: dominated by the nearer one, finite.
  const double far = density.log_density(vec({1e4}));
  CHECK(std::isfinite(far));
  CHECK_THAT(far, WithinRel(std::log(0.7) + log_norm - 0.5 * (1e4 - 100) * (1e4 - 100), 1e-12));
}

TEST_CASE("diagonal and full differ only through the correlations", "[trainer][metrics]") {
  GaussianMixture mix;
  mix.add(0.5, 0, vec({0, 0}), mat2(1, 0.9, 0.9, 1));
  mix.add(0.5, 1, vec({3, 3}), mat2(1, 0, 0, 1));
  const Eigen::VectorXd along = vec({1, 1}), across = vec({1, -1});
  const MixtureDensity full(mix, CovarianceForm::kFull), diag(mix, CovarianceForm::kDiagonal);
  // Along the correlation the full covariance is much more likely, across it much less.
  CHECK(full.log_density(along) > diag.log_density(along));
  CHECK(full.log_density(across) < diag.log_density(across));
  // Hand computation at `across` for the full form: comp 0 det 0.19, maha = 2 / 0.1 = 20 ...
  const double c0 = std::log(0.5) - 0.5 * (2 * kLog2Pi + std::log(0.19) + (1 + 1 + 2 * 0.9) / 0.19);
  // ... comp 1: identity, (x - mu) = (-2, -4): maha 20.
  const double c1 = std::log(0.5) - 0.5 * (2 * kLog2Pi + 20);
  const double expected = std::max(c0, c1) + std::log(std::exp(c0 - std::max(c0, c1)) + std::exp(c1 - std::max(c0, c1)));
  CHECK_THAT(full.log_density(across), WithinAbs(expected, 1e-12));
}

TEST_CASE("zero-weight components are skipped", "[trainer][metrics]") {
  GaussianMixture mix;
  mix.add(1.0, 0, vec({0.0}), one_by_one(1.0));
  mix.add(0.0, 1, vec({0.0}), one_by_one(1e-6));  // would dominate at 0 if counted
  CHECK_THAT(MixtureDensity(mix, CovarianceForm::kFull).log_density(vec({0.0})), WithinAbs(-0.5 * kLog2Pi, 1e-12));
}

TEST_CASE("a singular covariance is repaired and counted, never floored", "[trainer][metrics]") {
  GaussianMixture mix;
  mix.add(1.0, 0, vec({1.0, 2.0}), Eigen::MatrixXd::Zero(2, 2));
  const MixtureDensity full(mix, CovarianceForm::kFull), diag(mix, CovarianceForm::kDiagonal);
  CHECK(full.covariance_repairs() == 1);
  CHECK(diag.covariance_repairs() == 1);
  CHECK(std::isfinite(full.log_density(vec({1.0, 2.0}))));
  CHECK(std::isfinite(full.log_density(vec({1.5, 2.0}))));
  // A rank-1 covariance: repaired (one), finite.
  GaussianMixture rank1;
  rank1.add(1.0, 0, vec({0, 0}), mat2(1, 1, 1, 1));
  const MixtureDensity r(rank1, CovarianceForm::kFull);
  CHECK(r.covariance_repairs() == 1);
  CHECK(std::isfinite(r.log_density(vec({1, -1}))));
}

TEST_CASE("most likely component: highest weight, ties to the lower index", "[trainer][metrics]") {
  GaussianMixture mix;
  mix.add(0.4, 0, vec({0.0}), one_by_one(1));
  mix.add(0.6, 1, vec({10.0}), one_by_one(1));
  CHECK(hgp::most_likely_component(mix) == 1);
  mix.weight = {0.5, 0.5};
  CHECK(hgp::most_likely_component(mix) == 0);
  CHECK(hgp::most_likely_component(GaussianMixture()) == -1);
}

TEST_CASE("score_prediction: NLL per trial and step, RMSE of the most likely mean", "[trainer][metrics]") {
  // Step t: components N(0, 1) w 0.4 and N(10, 1) w 0.6 in both dims (dims uncorrelated).
  const int H = 3;
  std::vector<GaussianMixture> steps(H + 1);
  for (auto& m : steps) {
    m.add(0.4, 0, vec({0, 0}), mat2(1, 0, 0, 1));
    m.add(0.6, 1, vec({10, 10}), mat2(1, 0, 0, 1));
  }
  // Two trials sitting at 9: the most likely mean (10) is off by 1 in each dim -> RMSE 1,
  // although component 0 is closer to no one and the mixture mean (6) would give 3.
  const hgp::TrialSet test = constant_trials(2, H + 2, vec({9, 9}));
  hgp::PredictionScores s;
  std::string error;
  REQUIRE(hgp::score_prediction(steps, test, &s, &error));
  CHECK(s.n_trials == 2);
  CHECK(s.horizon == H);
  CHECK(s.nll_full.rows() == 2);
  CHECK(s.nll_full.cols() == H);
  CHECK_THAT(s.rmse(), WithinAbs(1.0, 1e-12));
  const double c1 = std::log(0.6) - 0.5 * (2 * kLog2Pi + 2);    // (9-10)^2 * 2
  const double c0 = std::log(0.4) - 0.5 * (2 * kLog2Pi + 162);  // 81 * 2
  const double nll = -(c1 + std::log1p(std::exp(c0 - c1)));
  CHECK_THAT(s.nll_mean(), WithinAbs(nll, 1e-12));
  CHECK_THAT(s.nll_std(), WithinAbs(0.0, 1e-12));
  CHECK_THAT(s.nll_diag_mean(), WithinAbs(nll, 1e-12));  // diagonal covariances: the same
  CHECK(s.rmse_per_step().size() == H);
  CHECK_THAT(s.rmse_per_step()[2], WithinAbs(1.0, 1e-12));
  CHECK(s.floored_densities == 0);
  CHECK(s.covariance_repairs == 0);
}

TEST_CASE("score_prediction: std over trials and steps, population form", "[trainer][metrics]") {
  std::vector<GaussianMixture> steps(3);
  for (auto& m : steps) m.add(1.0, 0, vec({0.0}), one_by_one(1.0));
  hgp::TrialSet test = constant_trials(2, 3, vec({0.0}));
  test.trials[1].X.setConstant(2.0);  // trial 1 at 2: NLL larger by 0.5 * 4 = 2
  hgp::PredictionScores s;
  std::string error;
  REQUIRE(hgp::score_prediction(steps, test, &s, &error));
  CHECK_THAT(s.nll_mean(), WithinAbs(0.5 * kLog2Pi + 1.0, 1e-12));
  CHECK_THAT(s.nll_std(), WithinAbs(1.0, 1e-12));  // values m-1, m+1 in equal numbers
  CHECK_THAT(s.rmse(), WithinAbs(std::sqrt(2.0), 1e-12));  // errors 0 and 2
}

TEST_CASE("score_prediction rejects short trials and dimension mismatches", "[trainer][metrics]") {
  std::vector<GaussianMixture> steps(5);
  for (auto& m : steps) m.add(1.0, 0, vec({0.0, 0.0}), mat2(1, 0, 0, 1));
  hgp::PredictionScores s;
  std::string error;
  CHECK_FALSE(hgp::score_prediction(steps, constant_trials(1, 4, vec({0, 0})), &s, &error));
  CHECK(error.find("rows") != std::string::npos);
  CHECK_FALSE(hgp::score_prediction(steps, constant_trials(1, 6, vec({0, 0, 0})), &s, &error));
  CHECK(hgp::score_prediction(steps, constant_trials(1, 6, vec({0, 0})), &s, &error));
}

TEST_CASE("log_sum_exp edge cases", "[trainer][metrics]") {
  CHECK(std::isinf(hgp::log_sum_exp({})));
  CHECK(hgp::log_sum_exp({}) < 0);
  CHECK_THAT(hgp::log_sum_exp({-1000.0, -1000.0}), WithinAbs(-1000.0 + std::log(2.0), 1e-12));
  CHECK_THAT(hgp::log_sum_exp({0.0, -INFINITY}), WithinAbs(0.0, 1e-15));
}
