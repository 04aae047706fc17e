// Tests of the unscented transform: exact through linear maps (1e-12); through a
// nonlinear map within the error of a 10^6-sample Monte Carlo; weights.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <string>

#include "gaussian_merge.hpp"
#include "hgp/ut_params.h"
#include "sampler.hpp"
#include "unscented.hpp"

namespace {

Eigen::MatrixXd random_covariance(int n, hgp::Rng& rng) {
  Eigen::MatrixXd a(n, n);
  rng.normals(a.data(), a.size());
  Eigen::MatrixXd c = a * a.transpose() / n;
  c.diagonal().array() += 0.1;
  return c;
}

}  // namespace

TEST_CASE("UT weights: defaults, sums, rejection", "[lib][ut]") {
  hgp::UtWeights w;
  REQUIRE(hgp::ut_weights(21, 0, 0, 0, &w));  // alpha 0 -> defaults 1, 0, 2
  CHECK(w.lambda == Approx(2.0));
  CHECK(w.mean_centre + 42 * w.other == Approx(1.0));
  CHECK(w.cov_centre == Approx(w.mean_centre));
  REQUIRE(hgp::ut_weights(4, 1e-3, 2, 0, &w));
  CHECK(w.mean_centre < -1e5);  // Merwe's tiny alpha: huge cancelling weights
  CHECK_FALSE(hgp::ut_weights(4, 1, 0, -4, &w));  // n + lambda = 0
  CHECK_FALSE(hgp::ut_weights(4, -1, 0, 1, &w));
  CHECK_FALSE(hgp::ut_weights(4, NAN, 0, 1, &w));
}

TEST_CASE("UT is exact through linear maps", "[lib][ut]") {
  hgp::Rng rng(1, 0);
  for (int n : {1, 3, 8}) {
    for (auto params : {std::array<double, 3>{1, 0, 2}, std::array<double, 3>{0.5, 2, 1},
                        std::array<double, 3>{1, 2, 0}}) {
      hgp::UtWeights w;
      REQUIRE(hgp::ut_weights(n, params[0], params[1], params[2], &w));
      const Eigen::MatrixXd cov = random_covariance(n, rng);
      Eigen::VectorXd mean(n);
      rng.normals(mean.data(), n);
      Eigen::MatrixXd factor(n, n);
      REQUIRE(hgp::psd_cholesky(n, cov.data(), factor.data()) == hgp::FactorResult::kPositiveDefinite);
      const int m = 5, points = hgp::ut_point_count(n);
      Eigen::MatrixXd a(m, n);
      rng.normals(a.data(), a.size());
      Eigen::VectorXd b(m);
      rng.normals(b.data(), m);
      Eigen::MatrixXd sigma(n, points), y(m, points);
      hgp::ut_sigma_points(w, mean.data(), factor.data(), sigma.data());
      y = (a * sigma).colwise() + b;
      Eigen::VectorXd ut_mean(m);
      Eigen::MatrixXd ut_cov(m, m);
      hgp::ut_moments(w, m, y.data(), ut_mean.data(), ut_cov.data());
      const Eigen::VectorXd exact_mean = a * mean + b;
      const Eigen::MatrixXd exact_cov = a * cov * a.transpose();
      CHECK((ut_mean - exact_mean).cwiseAbs().maxCoeff() <= 1e-12 * (1 + exact_mean.cwiseAbs().maxCoeff()));
      CHECK((ut_cov - exact_cov).cwiseAbs().maxCoeff() <= 1e-12 * (1 + exact_cov.cwiseAbs().maxCoeff()));
      CHECK(ut_cov == ut_cov.transpose());
    }
  }
}

TEST_CASE("UT through a nonlinear map agrees with a 10^6-sample Monte Carlo", "[lib][ut]") {
  const int n = 2, m = 2, samples = 1000000;
  Eigen::Vector2d mean(0.3, -0.5);
  Eigen::Matrix2d cov;
  cov << 0.04, 0.01, 0.01, 0.02;
  auto map = [](const double* x, double* y) {
    y[0] = std::sin(x[0]) + 0.2 * x[1] * x[1];
    y[1] = std::exp(0.3 * x[1]) * (1 + 0.1 * x[0]);
  };
  // kappa = 3 - n makes the sigma points' fourth moments along each axis those of the
  // Gaussian, so the remaining UT error is of higher order than the MC error here. (The
  // defaults, kappa = 2 for n = 2, differ from MC by ~sigma^4/3 = 5e-4 in Var sin(x0):
  // the UT's own approximation error, not a bug.)
  hgp::UtWeights w;
  REQUIRE(hgp::ut_weights(n, 1, 0, 3 - n, &w));
  Eigen::Matrix2d factor;
  REQUIRE(hgp::psd_cholesky(n, cov.data(), factor.data()) == hgp::FactorResult::kPositiveDefinite);
  Eigen::MatrixXd sigma(n, 5), y(m, 5);
  hgp::ut_sigma_points(w, mean.data(), factor.data(), sigma.data());
  for (int p = 0; p < 5; ++p) map(sigma.col(p).data(), y.col(p).data());
  Eigen::Vector2d ut_mean;
  Eigen::Matrix2d ut_cov;
  hgp::ut_moments(w, m, y.data(), ut_mean.data(), ut_cov.data());

  // Monte Carlo moments and their standard errors.
  hgp::Rng rng(2024, 7);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> ys(samples);
  for (int s = 0; s < samples; ++s) {
    Eigen::Vector2d z;
    rng.normals(z.data(), 2);
    const Eigen::Vector2d x = mean + factor * z;
    map(x.data(), ys[s].data());
    sum += ys[s];
  }
  const Eigen::Vector2d mc_mean = sum / samples;
  Eigen::Matrix2d mc_cov = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d fourth = Eigen::Matrix2d::Zero();
  for (const auto& v : ys) {
    const Eigen::Vector2d dv = v - mc_mean;
    mc_cov += dv * dv.transpose();
  }
  mc_cov /= samples - 1;
  for (const auto& v : ys) {
    const Eigen::Vector2d dv = v - mc_mean;
    const Eigen::Matrix2d e = dv * dv.transpose() - mc_cov;
    fourth += e.cwiseProduct(e);
  }
  fourth /= samples;
  for (int i = 0; i < m; ++i) {
    const double se_mean = std::sqrt(mc_cov(i, i) / samples);
    CHECK(std::fabs(ut_mean[i] - mc_mean[i]) <= 4 * se_mean + 2e-4);
    for (int j = 0; j < m; ++j) {
      const double se_cov = std::sqrt(fourth(i, j) / samples);
      CHECK(std::fabs(ut_cov(i, j) - mc_cov(i, j)) <= 4 * se_cov + 2e-4 * std::fabs(mc_cov(i, j)));
    }
  }
}

TEST_CASE("UT parameters: one rule names the parameter and its range", "[lib][ut]") {
  char message[160];
  auto check = [&](double alpha, double beta, double kappa, int n = 3) {
    const hgp_ut_params ut = {alpha, beta, kappa};
    message[0] = 0;
    return hgp_ut_params_check(n, &ut, message, sizeof(message));
  };
  CHECK(check(0, -1e100, -50) == HGP_OK);  // alpha 0: the defaults, beta and kappa unused
  CHECK(check(1, 2, 0) == HGP_OK);
  CHECK(check(1e-3, 2, 0) == HGP_OK);
  CHECK(check(1, -1e100, 0) == HGP_ERR_BAD_REQUEST);
  CHECK(std::string(message) == "ut_beta -1e+100 outside [0, 10]");
  CHECK(check(1e-300, 0, 0) == HGP_ERR_BAD_REQUEST);
  CHECK(std::string(message) == "ut_alpha 1e-300 outside [0.0001, 1] (0 selects the defaults)");
  CHECK(check(1, 0, -3) == HGP_ERR_BAD_REQUEST);
  CHECK(std::string(message) == "ut_kappa -3 outside [-2.999, 100] (n + kappa > 0, n = n_x + n_u = 3)");
  CHECK(check(NAN, 0, 0) == HGP_ERR_BAD_REQUEST);
  // The runtime's weights follow the same rule.
  hgp::UtWeights w;
  CHECK_FALSE(hgp::ut_weights(3, 1, -1e100, 0, &w));
  CHECK_FALSE(hgp::ut_weights(3, 1e-300, 0, 0, &w));
  CHECK(hgp::ut_weights(3, 1, 0, -2.5, &w));
}
