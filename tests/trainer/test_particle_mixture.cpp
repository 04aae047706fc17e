// Tests of particle_mixture: the plug-in mixture from responsibilities (hard ones give the sample
// moments), two separated particle blobs become two components, degenerate particles fall back
// to one Gaussian and still give a finite density; the covariance floor bounds a collapsed
// component exactly at diag(f) and leaves wide ones alone.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>

#include "particle_mixture.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Eigen::MatrixXd blobs(int per_blob, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd p(2 * per_blob, 2);
  for (int i = 0; i < 2 * per_blob; ++i) {
    const double centre = i < per_blob ? 0.0 : 5.0;  // position 0 (stuck) or 5 (slipped)
    p(i, 0) = centre + 0.05 * normal(rng);
    p(i, 1) = (i < per_blob ? 0.0 : 2.0) + 0.1 * normal(rng);
  }
  return p;
}

}  // namespace

TEST_CASE("hard responsibilities give the clusters' sample moments + reg_covar", "[trainer][particles]") {
  Eigen::MatrixXd x(4, 1);
  x << 0, 2, 10, 14;
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(4, 2);
  r(0, 0) = r(1, 0) = r(2, 1) = r(3, 1) = 1;
  const hgp::GaussianMixture m = hgp::mixture_from_responsibilities(x, r, 1e-6, 1e-6);
  REQUIRE(m.size() == 2);
  CHECK_THAT(m.weight[0], WithinAbs(0.5, 1e-15));
  CHECK_THAT(m.mean[0][0], WithinAbs(1.0, 1e-15));
  CHECK_THAT(m.cov[0](0, 0), WithinAbs(1.0 + 1e-6, 1e-15));  // population variance of {0, 2}
  CHECK_THAT(m.mean[1][0], WithinAbs(12.0, 1e-15));
  CHECK_THAT(m.cov[1](0, 0), WithinAbs(4.0 + 1e-6, 1e-15));
  CHECK(m.mode[0] == -1);
}

TEST_CASE("soft responsibilities weight the moments; empty clusters are dropped", "[trainer][particles]") {
  Eigen::MatrixXd x(2, 1);
  x << 0, 4;
  Eigen::MatrixXd r(2, 3);
  r << 0.75, 0.25, 0,
       0.25, 0.75, 0;
  const hgp::GaussianMixture m = hgp::mixture_from_responsibilities(x, r, 0.0, 1e-6);
  REQUIRE(m.size() == 2);
  CHECK_THAT(m.mean[0][0], WithinAbs(1.0, 1e-15));            // (0.75 * 0 + 0.25 * 4) / 1
  CHECK_THAT(m.cov[0](0, 0), WithinAbs(0.75 * 1 + 0.25 * 9, 1e-12));
  CHECK_THAT(m.weight[1], WithinAbs(0.5, 1e-15));
}

TEST_CASE("two separated blobs become two components with their moments", "[trainer][particles]") {
  const Eigen::MatrixXd p = blobs(25, 7);
  hgp::ParticleMixtureOptions options;
  options.seed = 3;
  hgp::GaussianMixture m;
  hgp::ParticleMixtureReport report;
  std::string error;
  REQUIRE(hgp::fit_particle_mixture(p, options, &m, &report, &error));
  CHECK_FALSE(report.single_gaussian_fallback);
  int heavy = 0;
  for (int k = 0; k < m.size(); ++k)
    if (m.weight[k] > 0.1) {
      ++heavy;
      CHECK_THAT(m.weight[k], WithinAbs(0.5, 0.02));
      const bool slipped = m.mean[k][0] > 2.5;
      CHECK_THAT(m.mean[k][0], WithinAbs(slipped ? 5.0 : 0.0, 0.05));
      CHECK_THAT(std::sqrt(m.cov[k](0, 0)), WithinRel(0.05, 0.4));
    }
  CHECK(heavy == 2);
  double total = 0;
  for (double w : m.weight) total += w;
  CHECK_THAT(total, WithinAbs(1.0, 1e-12));
  // The density of a point in a blob is that blob's: finite, far above a point between them.
  const hgp::MixtureDensity d(m, hgp::CovarianceForm::kFull);
  Eigen::VectorXd in(2), between(2);
  in << 5.0, 2.0;
  between << 2.5, 1.0;
  CHECK(d.log_density(in) > d.log_density(between) + 100);
  CHECK(std::isfinite(d.log_density(between)));
}

TEST_CASE("identical particles fall back to one Gaussian with reg_covar", "[trainer][particles]") {
  const Eigen::MatrixXd p = Eigen::MatrixXd::Constant(50, 2, 1.0);
  hgp::ParticleMixtureOptions options;
  hgp::GaussianMixture m;
  hgp::ParticleMixtureReport report;
  std::string error;
  REQUIRE(hgp::fit_particle_mixture(p, options, &m, &report, &error));
  CHECK(report.single_gaussian_fallback);
  CHECK_FALSE(report.fallback_reason.empty());
  REQUIRE(m.size() == 1);
  CHECK_THAT(m.cov[0](0, 0), WithinAbs(options.reg_covar, 1e-18));
  Eigen::VectorXd x(2);
  x << 1.0, 1.001;
  CHECK(std::isfinite(hgp::MixtureDensity(m, hgp::CovarianceForm::kFull).log_density(x)));
}

TEST_CASE("non-finite particles are an error, not a density", "[trainer][particles]") {
  Eigen::MatrixXd p = blobs(10, 1);
  p(3, 1) = NAN;
  hgp::GaussianMixture m;
  std::string error;
  CHECK_FALSE(hgp::fit_particle_mixture(p, hgp::ParticleMixtureOptions(), &m, nullptr, &error));
  CHECK(error.find("not finite") != std::string::npos);
}

TEST_CASE("the covariance floor raises a collapsed component to exactly diag(f)", "[trainer][particles]") {
  // 45 particles around the origin and one cluster of 5 identical ones at (5, 5) (hard
  // responsibilities: the plug-in estimate of a cluster the DPGMM isolates): that component has
  // covariance reg_covar I, and a point 0.05 away scores an NLL above 1000.
  Eigen::MatrixXd p(50, 2), r = Eigen::MatrixXd::Zero(50, 2);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 0.1);
  for (int i = 0; i < 45; ++i) p.row(i) << normal(rng), normal(rng);
  for (int i = 45; i < 50; ++i) p.row(i) << 5.0, 5.0;
  r.col(0).head(45).setOnes();
  r.col(1).tail(5).setOnes();
  hgp::GaussianMixture m = hgp::mixture_from_responsibilities(p, r, 1e-6, 1e-6);
  REQUIRE(m.size() == 2);
  Eigen::VectorXd x(2);
  x << 5.0, 5.05;
  const double nll_before = -hgp::MixtureDensity(m, hgp::CovarianceForm::kFull).log_density(x);
  CHECK(nll_before > 1000);
  const Eigen::VectorXd f = Eigen::VectorXd::Constant(2, 1e-3);
  const hgp::GaussianMixture before = m;
  CHECK(hgp::floor_covariances(f, &m) == 1);  // the blob (variance 0.01) is already wider
  CHECK((m.cov[0].array() == before.cov[0].array()).all());
  CHECK_THAT(m.weight[1], WithinAbs(0.1, 1e-15));
  CHECK((m.cov[1] - Eigen::Matrix2d::Identity() * 1e-3).cwiseAbs().maxCoeff() < 1e-15);
  // Bounded: the NLL of a point 0.05 = 1.58 sd away under N(mu, 1e-3 I) of weight 0.1.
  const double bound = -std::log(0.1) + std::log(2 * M_PI) + 0.5 * std::log(1e-6) + 0.5 * 2.5;
  const double nll_after = -hgp::MixtureDensity(m, hgp::CovarianceForm::kFull).log_density(x);
  CHECK(nll_after <= bound + 1e-9);
  CHECK(nll_after < 0);
  // Every component is now >= diag(f) and >= what it was (Loewner order).
  for (int k = 0; k < m.size(); ++k) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> above_f(m.cov[k] - Eigen::MatrixXd(f.asDiagonal()));
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> above_old(m.cov[k] - before.cov[k]);
    CHECK(above_f.eigenvalues().minCoeff() > -1e-15);
    CHECK(above_old.eigenvalues().minCoeff() > -1e-15);
  }
}

TEST_CASE("the covariance floor leaves wide components exactly, raises a thin direction only", "[trainer][particles]") {
  hgp::GaussianMixture m;
  Eigen::MatrixXd wide(2, 2), thin(2, 2);
  wide << 0.5, 0.1, 0.1, 0.3;
  thin << 1.0, 1.0, 1.0, 1.0;  // rank 1: zero variance along (1, -1)
  m.add(0.5, -1, Eigen::Vector2d(0, 0), wide);
  m.add(0.5, -1, Eigen::Vector2d(1, 1), thin);
  const Eigen::Vector2d f(0.01, 0.04);
  CHECK(hgp::floor_covariances(f, &m) == 1);
  CHECK((m.cov[0].array() == wide.array()).all());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> above_f(m.cov[1] - Eigen::MatrixXd(f.asDiagonal()));
  CHECK(above_f.eigenvalues().minCoeff() > -1e-14);
  CHECK(above_f.eigenvalues().minCoeff() < 1e-12);  // raised just to the floor, not beyond
  // In whitened coordinates the large direction keeps its variance: the sum along (1, 1) grows
  // only by what the floor adds.
  CHECK(m.cov[1](0, 0) >= 1.0);
  // A floor with a zero entry is no floor at all.
  hgp::GaussianMixture n;
  n.add(1.0, -1, Eigen::Vector2d(0, 0), thin);
  CHECK(hgp::floor_covariances(Eigen::Vector2d(0.0, 0.04), &n) == 0);
  CHECK((n.cov[0].array() == thin.array()).all());
}
