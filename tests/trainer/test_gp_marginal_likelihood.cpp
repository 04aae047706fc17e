// Exact GP negative log marginal likelihood: value, analytic gradient, jitter escalation.
#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "gp_marginal_likelihood.hpp"
#include "gp_trainer.hpp"
#include "gradient_check.hpp"

namespace {

// Inputs (n x d) and centred targets of a smooth function plus noise, seeded.
void make_likelihood_data(int n, int d, uint64_t seed, Eigen::MatrixXd* x, Eigen::VectorXd* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  x->resize(n, d);
  y->resize(n);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < d; ++i) (*x)(a, i) = normal(rng);
    (*y)(a) = std::sin(2 * (*x)(a, 0)) + 0.3 * (*x).row(a).squaredNorm() + 0.1 * normal(rng);
  }
  y->array() -= y->mean();
}

}  // namespace

TEST_CASE("exact NLML equals the dense Gaussian log density", "[trainer][gp]") {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  make_likelihood_data(25, 3, 11, &x, &y);
  Eigen::VectorXd p(5);
  p << std::log(0.7), std::log(1.3), std::log(2.0), std::log(0.8), std::log(0.05);
  hgp::ExactGpNlml nlml(x, y);
  double value = 0;
  REQUIRE(nlml.Evaluate(p.data(), &value, nullptr));

  // Reference: K built entry by entry, log N(y | 0, K) by a fresh LDLT.
  Eigen::MatrixXd k(25, 25);
  for (int a = 0; a < 25; ++a)
    for (int b = 0; b < 25; ++b) {
      double sq = 0;
      for (int i = 0; i < 3; ++i) sq += std::pow((x(a, i) - x(b, i)) / std::exp(p(i)), 2);
      k(a, b) = 0.8 * std::exp(-0.5 * sq) + (a == b ? 0.05 : 0.0);
    }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(k);
  const double reference = 0.5 * y.dot(ldlt.solve(y)) +
                           0.5 * ldlt.vectorD().array().log().sum() + 12.5 * std::log(2 * M_PI);
  CHECK_THAT(value, Catch::Matchers::WithinRel(reference, 1e-12));
}

TEST_CASE("exact NLML gradient matches central differences", "[trainer][gp]") {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  make_likelihood_data(40, 4, 7, &x, &y);
  hgp::ExactGpNlml nlml(x, y);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0, 0.5);
  double worst = 0;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd p(6);
    for (int i = 0; i < 4; ++i) p(i) = std::log(1.5) + normal(rng);
    p(4) = normal(rng);
    p(5) = std::log(0.05) + normal(rng);
    worst = std::max(worst, hgp_test::gradient_check(nlml, p, 1e-5));
  }
  INFO("worst relative gradient error " << worst);
  CHECK(worst < 1e-7);
}

TEST_CASE("exact NLML escalates jitter for a singular K and fails on NaN", "[trainer][gp]") {
  Eigen::MatrixXd x(6, 2);
  x << 0, 0, 0, 0, 1, 1, 1, 1, 2, 0, 2, 0;  // duplicated points: K_f singular
  Eigen::VectorXd y(6);
  y << 0.1, 0.1, -0.2, -0.2, 0.05, 0.05;
  // Moved, not copied: GCC 12 at -O1 takes a copy of these comma-initialised vectors for a
  // read of uninitialised memory (-Wmaybe-uninitialized, a false positive).
  hgp::ExactGpNlml nlml(std::move(x), std::move(y));
  Eigen::VectorXd p(4);
  p << 0, 0, 0, -745;  // noise var ~ 5e-324: no regularisation left
  double value = 0;
  REQUIRE(nlml.Evaluate(p.data(), &value, nullptr));
  CHECK(nlml.jitter_escalations() > 0);
  CHECK(nlml.last_jitter() > 0);
  CHECK(nlml.last_jitter() <= hgp::kMaxRelativeJitter);

  p(0) = std::nan("");
  CHECK_FALSE(nlml.Evaluate(p.data(), &value, nullptr));
}

TEST_CASE("soft box penalty is zero inside, C1 outside, with its gradient", "[trainer][gp]") {
  const hgp::LogHyperBox box = hgp::make_log_box(hgp::GpHyperBox{}, 2, 10, 1e-6);
  Eigen::VectorXd inside(4), outside(4), gradient = Eigen::VectorXd::Zero(4);
  inside << 0, 1, 0, std::log(0.1);
  CHECK(hgp::soft_box_penalty(box, inside.data(), gradient.data()) == 0);
  CHECK(gradient.isZero());
  outside << std::log(1e-3), std::log(1e4), 0, std::log(1e-8);
  const double penalty = hgp::soft_box_penalty(box, outside.data(), gradient.data());
  CHECK(penalty > 0);
  for (int i = 0; i < 4; ++i) {
    Eigen::VectorXd plus = outside, minus = outside;
    plus(i) += 1e-6;
    minus(i) -= 1e-6;
    const double numeric = (hgp::soft_box_penalty(box, plus.data(), nullptr) -
                            hgp::soft_box_penalty(box, minus.data(), nullptr)) / 2e-6;
    CHECK_THAT(gradient(i), Catch::Matchers::WithinAbs(numeric, 1e-6 * std::max(1.0, std::abs(numeric))));
  }
}
