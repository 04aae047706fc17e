// Tests of the linear Gaussian policy: time indexing, clipping, the exact joint
// p(x, u), the UT joint through the clip against Monte Carlo, when the clip may be
// skipped, and the guard samples against the rollout's loop.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <vector>

#include "gaussian_merge.hpp"
#include "policy.hpp"
#include "policy_samples_reference.hpp"
#include "sampler.hpp"

namespace {
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Standard normal entries, in order, from rng.
Eigen::MatrixXd normals(hgp::Rng& rng, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  rng.normals(m.data(), m.size());
  return m;
}

// A random gain K, offset k and state mean mu, drawn in that order from rng.
struct RandomGainAndMean {
  RandomGainAndMean(hgp::Rng& rng, int n_x, int n_u) : K(n_u, n_x), k(n_u), mu(n_x) {
    rng.normals(K.data(), K.size());
    rng.normals(k.data(), n_u);
    rng.normals(mu.data(), n_x);
  }
  RowMajor K;
  Eigen::VectorXd k, mu;
};
}  // namespace

TEST_CASE("policy step indexing and clipping", "[lib][policy]") {
  const int n_x = 2, n_u = 1;
  const double K[3 * 2] = {1, 0, 0, 1, 2, 2};
  const double k[3] = {0, 10, 20};
  const double S[3] = {0, 0, 0};
  const double lo[1] = {-1}, hi[1] = {15};
  hgp_policy p{3, K, k, S, nullptr, nullptr};
  const double x[2] = {1, 2}, e[1] = {0.5};
  double u[1];
  hgp::policy_action(hgp::policy_step(p, n_x, n_u, 0), x, e, u);
  CHECK(u[0] == 1.5);
  hgp::policy_action(hgp::policy_step(p, n_x, n_u, 1), x, e, u);
  CHECK(u[0] == 12.5);
  p.u_min = lo;
  p.u_max = hi;
  hgp::policy_action(hgp::policy_step(p, n_x, n_u, 2), x, e, u);
  CHECK(u[0] == 15);
  hgp_policy invariant{1, K, k, S, lo, hi};
  CHECK(hgp::policy_step(invariant, n_x, n_u, 7).gain == K);
  double in_place[1] = {-9};
  hgp::policy_action(hgp::policy_step(invariant, n_x, n_u, 0), x, in_place, in_place);
  CHECK(in_place[0] == -1);
}

TEST_CASE("unclipped joint p(x,u) is exact", "[lib][policy]") {
  const int n_x = 3, n_u = 2, d = 5;
  hgp::Rng rng(5, 5);
  const RandomGainAndMean random(rng, n_x, n_u);
  const RowMajor& K = random.K;
  const Eigen::VectorXd &k = random.k, &mu = random.mu;
  const Eigen::MatrixXd a = normals(rng, n_x, n_x), b = normals(rng, n_u, n_u);
  const Eigen::MatrixXd P = a * a.transpose(), S = b * b.transpose();
  hgp_policy policy{1, K.data(), k.data(), S.data(), nullptr, nullptr};
  Eigen::VectorXd jm(d);
  Eigen::MatrixXd jc(d, d);
  hgp::policy_joint_exact(hgp::policy_step(policy, n_x, n_u, 0), mu.data(), P.data(), jm.data(), jc.data());
  Eigen::MatrixXd expected(d, d);
  expected << P, P * K.transpose(), K * P, K * P * K.transpose() + S;
  CHECK((jm.head(n_x) - mu).norm() == 0);
  CHECK((jm.tail(n_u) - (K * mu + k)).cwiseAbs().maxCoeff() < 1e-13);
  CHECK((jc - expected).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(jc == jc.transpose());
}

TEST_CASE("the joint's factor from those of P and S is a Cholesky factor of the exact joint", "[lib][policy]") {
  const int n_x = 4, n_u = 3, d = n_x + n_u;
  hgp::Rng rng(9, 2);
  const RandomGainAndMean random(rng, n_x, n_u);
  const RowMajor& K = random.K;
  const Eigen::VectorXd &k = random.k, &mu = random.mu;
  const Eigen::MatrixXd a = normals(rng, n_x, n_x), b = normals(rng, n_u, n_u - 1);
  // P positive definite, S of rank n_u - 1 (semidefinite: a zero column in its factor).
  const Eigen::MatrixXd P = a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n_x, n_x), S = b * b.transpose();
  hgp_policy policy{1, K.data(), k.data(), S.data(), nullptr, nullptr};
  const hgp::PolicyStep step = hgp::policy_step(policy, n_x, n_u, 0);
  Eigen::MatrixXd p_factor(n_x, n_x), s_factor(n_u, n_u), joint_factor(d, d), jc(d, d);
  REQUIRE(hgp::psd_cholesky(n_x, P.data(), p_factor.data()) == hgp::FactorResult::kPositiveDefinite);
  REQUIRE(hgp::psd_cholesky(n_u, S.data(), s_factor.data()) == hgp::FactorResult::kSemidefinite);
  Eigen::VectorXd jm(d);
  hgp::policy_joint_exact(step, mu.data(), P.data(), jm.data(), jc.data());
  hgp::policy_joint_factor(step, p_factor.data(), s_factor.data(), joint_factor.data());
  CHECK(joint_factor.isLowerTriangular());
  CHECK((joint_factor * joint_factor.transpose() - jc).cwiseAbs().maxCoeff() < 1e-12 * jc.cwiseAbs().maxCoeff());
}

TEST_CASE("clipped joint by UT matches Monte Carlo of the clipped policy", "[lib][policy]") {
  const int n_x = 2, n_u = 1, d = 3;
  const double K[2] = {1.0, 0.5}, k[1] = {0.1}, S[1] = {0.04};
  const double lo[1] = {-0.3}, hi[1] = {0.8};
  hgp_policy policy{1, K, k, S, lo, hi};
  const hgp::PolicyStep step = hgp::policy_step(policy, n_x, n_u, 0);
  const Eigen::Vector2d mu(0.2, -0.1);
  Eigen::Matrix2d P;
  P << 0.01, 0.002, 0.002, 0.02;
  Eigen::Matrix2d lx;
  double ls[1] = {0.2};
  REQUIRE(hgp::psd_cholesky(2, P.data(), lx.data()) == hgp::FactorResult::kPositiveDefinite);
  hgp::UtWeights w;
  REQUIRE(hgp::ut_weights(d, 1, 0, 2, &w));
  Eigen::MatrixXd points(d, 7), outputs(d, 7), factor(d, d);
  Eigen::VectorXd jm(d);
  Eigen::MatrixXd jc(d, d);
  hgp::policy_joint_unscented(step, w, mu.data(), lx.data(), ls, points.data(), outputs.data(),
                              factor.data(), jm.data(), jc.data());
  // Monte Carlo of the true clipped joint.
  hgp::Rng rng(77, 0);
  const int samples = 400000;
  Eigen::VectorXd m = Eigen::VectorXd::Zero(d);
  Eigen::MatrixXd second = Eigen::MatrixXd::Zero(d, d);
  for (int s = 0; s < samples; ++s) {
    double z[3];
    rng.normals(z, 3);
    Eigen::VectorXd xu(d);
    xu.head(2) = mu + lx * Eigen::Vector2d(z[0], z[1]);
    const double e = ls[0] * z[2];
    hgp::policy_action(step, xu.data(), &e, xu.data() + 2);
    m += xu;
    second += xu * xu.transpose();
  }
  m /= samples;
  const Eigen::MatrixXd mc_cov = second / samples - m * m.transpose();
  // The UT of a clip is an approximation: a few percent of the spread.
  CHECK((jm - m).cwiseAbs().maxCoeff() < 0.02);
  CHECK((jc - mc_cov).cwiseAbs().maxCoeff() < 0.1 * mc_cov.cwiseAbs().maxCoeff());
  CHECK(jc.block(0, 0, 2, 2).isApprox(P, 1e-12));  // x block untouched by the clip
}

namespace {

// A random policy of the given size with its exact joint at a random p(x).
struct RandomPolicy {
  RandomPolicy(int n_x_, int n_u_, uint64_t seed) : n_x(n_x_), n_u(n_u_), K(n_u_, n_x_), k(n_u_), S(n_u_, n_u_),
      mu(n_x_), P(n_x_, n_x_), lx(n_x_, n_x_), ls(n_u_, n_u_), lo(n_u_), hi(n_u_) {
    hgp::Rng rng(seed, 0);
    rng.normals(K.data(), K.size());
    rng.normals(k.data(), n_u);
    rng.normals(mu.data(), n_x);
    rng.normals(lx.data(), lx.size());
    rng.normals(ls.data(), ls.size());
    lx = Eigen::MatrixXd(lx.triangularView<Eigen::Lower>()) * 0.3;
    ls = Eigen::MatrixXd(ls.triangularView<Eigen::Lower>()) * 0.3;
    P = lx * lx.transpose();
    S = ls * ls.transpose();
    lo.setConstant(-1e9);
    hi.setConstant(1e9);
  }
  hgp::PolicyStep step(bool lower, bool upper) {
    policy = hgp_policy{1, K.data(), k.data(), S.data(), lower ? lo.data() : nullptr, upper ? hi.data() : nullptr};
    return hgp::policy_step(policy, n_x, n_u, 0);
  }
  int n_x, n_u;
  RowMajor K;
  Eigen::VectorXd k;
  Eigen::MatrixXd S;
  Eigen::VectorXd mu;
  Eigen::MatrixXd P, lx, ls;
  Eigen::VectorXd lo, hi;
  hgp_policy policy{};
};

}  // namespace

TEST_CASE("the clip is inactive only with every bound beyond n_sigma sd of the unclipped u", "[lib][policy]") {
  RandomPolicy p(4, 3, 31);
  const int d = 7;
  Eigen::VectorXd jm(d);
  Eigen::MatrixXd jc(d, d);
  hgp::policy_joint_exact(p.step(false, false), p.mu.data(), p.P.data(), jm.data(), jc.data());
  const double n_sigma = 8;
  CHECK(hgp::policy_clip_inactive(p.step(false, false), jm.data(), jc.data(), n_sigma));  // no bounds
  CHECK(hgp::policy_clip_inactive(p.step(true, true), jm.data(), jc.data(), n_sigma));    // far away
  const int r = 1, i = p.n_x + r;  // action r is joint coordinate n_x + r
  const double mean = jm(i), sd = std::sqrt(jc(i, i));
  REQUIRE(sd > 0.01);
  for (const bool lower : {true, false}) {
    double& bound = lower ? p.lo(r) : p.hi(r);
    const double side = lower ? -1 : 1;
    bound = mean + side * 7.9 * sd;  // within 8 sd: the clip may act
    CHECK_FALSE(hgp::policy_clip_inactive(p.step(true, true), jm.data(), jc.data(), n_sigma));
    CHECK_FALSE(hgp::policy_clip_inactive(p.step(lower, !lower), jm.data(), jc.data(), n_sigma));
    CHECK(hgp::policy_clip_inactive(p.step(!lower, lower), jm.data(), jc.data(), n_sigma));  // the other side only
    bound = mean + side * 8.1 * sd;
    CHECK(hgp::policy_clip_inactive(p.step(true, true), jm.data(), jc.data(), n_sigma));
    bound = side * 1e9;
  }
  // A coordinate without spread exactly at its bound: the clip is on its edge.
  Eigen::MatrixXd degenerate = jc;
  degenerate.row(i).setZero();
  degenerate.col(i).setZero();
  p.hi(r) = mean;
  CHECK_FALSE(hgp::policy_clip_inactive(p.step(true, true), jm.data(), degenerate.data(), n_sigma));
  p.hi(r) = std::nextafter(mean, INFINITY);
  CHECK(hgp::policy_clip_inactive(p.step(true, true), jm.data(), degenerate.data(), n_sigma));
  // A broken variance proves nothing.
  degenerate(i, i) = std::nan("");
  CHECK_FALSE(hgp::policy_clip_inactive(p.step(true, true), jm.data(), degenerate.data(), n_sigma));
  degenerate(i, i) = -1e-300;
  CHECK_FALSE(hgp::policy_clip_inactive(p.step(true, true), jm.data(), degenerate.data(), n_sigma));
}

TEST_CASE("draw_policy_samples is bitwise the rollout's sample loop", "[lib][policy]") {
  struct Case {
    int n_x, n_u, n_samples;
    bool lower, upper;
  };
  // The arm's size (even and odd counts, one- and two-sided clips; 8 and 29 samples: the
  // short block, alone and after a long one), a single sample, no clip, many actions, and
  // a state too large for the blocked path (the per-pair one).
  const Case cases[] = {{14, 7, 210, true, true}, {14, 7, 211, true, false}, {14, 7, 256, false, true},
                        {14, 7, 8, true, true},   {14, 7, 29, false, true},  {14, 7, 1, true, true},
                        {3, 2, 2, false, false},  {5, 70, 33, true, true},   {300, 2, 21, true, true}};
  for (const Case& c : cases) {
    CAPTURE(c.n_x, c.n_u, c.n_samples, c.lower, c.upper);
    RandomPolicy p(c.n_x, c.n_u, uint64_t(c.n_x * 1000 + c.n_samples));
    // Bounds near the mean action, so that a good share of the samples is clipped.
    p.lo = p.k.array() - 0.5;
    p.hi = p.k.array() + 0.5;
    const hgp::PolicyStep step = p.step(c.lower, c.upper);
    const int d = c.n_x + c.n_u, pairs = (c.n_samples + 1) / 2;
    std::vector<double> normals(size_t(pairs) * d);
    hgp::Rng rng(5, uint64_t(d));
    rng.normals(normals.data(), normals.size());
    const double sentinel = -12345.0;
    std::vector<double> expected(size_t(c.n_samples) * d), got(size_t(c.n_samples) * d + 8, sentinel);
    hgp_test::reference_policy_samples(step, p.mu.data(), p.lx.data(), p.ls.data(), normals.data(), c.n_samples,
                                       expected.data());
    hgp::draw_policy_samples(step, p.mu.data(), p.lx.data(), p.ls.data(), normals.data(), c.n_samples, got.data());
    CHECK(std::memcmp(expected.data(), got.data(), expected.size() * sizeof(double)) == 0);
    for (size_t j = expected.size(); j < got.size(); ++j) CHECK(got[j] == sentinel);  // nothing past the end
    int clipped = 0;
    for (int k = 0; k < c.n_samples; ++k)
      for (int r = 0; r < c.n_u; ++r) {
        const double u = got[size_t(k) * d + c.n_x + r];
        clipped += (c.lower && u == p.lo(r)) || (c.upper && u == p.hi(r));
      }
    if ((c.lower || c.upper) && c.n_samples > 2) CHECK(clipped > 0);
  }
}
