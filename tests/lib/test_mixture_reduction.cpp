// Tests of the component budget's mixture reduction (mixture_reduction.hpp): log det, the
// Runnalls bound against the KL divergence of a merge estimated by Monte Carlo, the greedy
// choice, and what a reduction keeps (each group's moments, the groups apart).
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "gaussian_merge.hpp"
#include "mixture_reduction.hpp"
#include "reduction_buffers.hpp"
#include "sampler.hpp"

namespace {

// A mixture of `groups` groups of up to `stride` components of dimension n, filled by
// add(), with the reduction's scratch.
struct TestMixture : hgp_test::ReductionBuffers {
  using ReductionBuffers::ReductionBuffers;
  void add(int g, double w, const Eigen::VectorXd& m, const Eigen::MatrixXd& c) {
    const size_t slot = size_t(g) * stride + count[g]++;
    weight[slot] = w;
    Eigen::Map<Eigen::VectorXd>(mean.data() + slot * n, n) = m;
    Eigen::Map<Eigen::MatrixXd>(cov.data() + slot * n * n, n, n) = c;
  }
  size_t slot(int g, int k) const { return size_t(g) * stride + k; }
  Eigen::VectorXd m(int g, int k) const { return Eigen::Map<const Eigen::VectorXd>(mean.data() + slot(g, k) * n, n); }
  Eigen::MatrixXd c(int g, int k) const {
    return Eigen::Map<const Eigen::MatrixXd>(cov.data() + slot(g, k) * n * n, n, n);
  }
  int reduce(int budget) { return hgp::reduce_mixture(mixture(), budget, scratch()); }
  double bound(int g, int i, int j) {
    const double ld_i = hgp::log_det_psd(n, cov.data() + slot(g, i) * n * n, factor.data());
    const double ld_j = hgp::log_det_psd(n, cov.data() + slot(g, j) * n * n, factor.data());
    return hgp::runnalls_bound(n, weight[slot(g, i)], mean.data() + slot(g, i) * n, cov.data() + slot(g, i) * n * n,
                               ld_i, weight[slot(g, j)], mean.data() + slot(g, j) * n,
                               cov.data() + slot(g, j) * n * n, ld_j, pair());
  }
};

struct Component {
  double w;
  Eigen::VectorXd m;
  Eigen::MatrixXd c;
};

double log_density(const std::vector<Component>& mix, const Eigen::VectorXd& x) {
  double total = 0;
  for (const Component& k : mix) total += k.w;
  double best = -INFINITY;
  std::vector<double> terms;
  for (const Component& k : mix) {
    Eigen::LLT<Eigen::MatrixXd> llt(k.c);
    const Eigen::VectorXd z = llt.matrixL().solve(x - k.m);
    double log_det = 0;
    for (int i = 0; i < x.size(); ++i) log_det += 2 * std::log(llt.matrixL()(i, i));
    const double v = std::log(k.w / total) - 0.5 * (z.squaredNorm() + log_det + x.size() * std::log(2 * M_PI));
    terms.push_back(v);
    best = std::fmax(best, v);
  }
  double sum = 0;
  for (double v : terms) sum += std::exp(v - best);
  return best + std::log(sum);
}

// KL(p || q) by Monte Carlo from p with common draws; *se its standard error.
double kl_monte_carlo(const std::vector<Component>& p, const std::vector<Component>& q, int draws, uint64_t seed,
                      double* se) {
  const int n = int(p[0].m.size());
  hgp::Rng rng(seed, 0);
  std::vector<double> z(size_t(draws) * (n + 1));
  rng.normals(z.data(), z.size());
  double total = 0;
  for (const Component& k : p) total += k.w;
  double sum = 0, sum2 = 0;
  for (int d = 0; d < draws; ++d) {
    // Component by the uniform from the (n+1)-th normal's CDF.
    const double u = 0.5 * std::erfc(-z[size_t(d) * (n + 1) + n] / std::sqrt(2.0));
    double acc = 0;
    size_t which = p.size() - 1;
    for (size_t k = 0; k < p.size(); ++k) {
      acc += p[k].w / total;
      if (u < acc) {
        which = k;
        break;
      }
    }
    const Eigen::Map<const Eigen::VectorXd> e(z.data() + size_t(d) * (n + 1), n);
    const Eigen::VectorXd x = p[which].m + Eigen::LLT<Eigen::MatrixXd>(p[which].c).matrixL() * e;
    const double v = log_density(p, x) - log_density(q, x);
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / draws;
  *se = std::sqrt(std::fmax(sum2 / draws - mean * mean, 0.0) / draws);
  return mean;
}

// p with components i and j replaced by their moment match.
std::vector<Component> merged(const std::vector<Component>& p, size_t i, size_t j) {
  std::vector<Component> q;
  const double w = p[i].w + p[j].w;
  const Eigen::VectorXd m = (p[i].w * p[i].m + p[j].w * p[j].m) / w;
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(m.size(), m.size());
  for (size_t k : {i, j}) c += p[k].w / w * (p[k].c + (p[k].m - m) * (p[k].m - m).transpose());
  for (size_t k = 0; k < p.size(); ++k)
    if (k != i && k != j) q.push_back(p[k]);
  q.push_back({w, m, c});
  return q;
}

Eigen::MatrixXd random_cov(hgp::Rng& rng, int n, double scale) {
  Eigen::MatrixXd a(n, n);
  rng.normals(a.data(), a.size());
  return scale * (a * a.transpose() / n + 0.2 * Eigen::MatrixXd::Identity(n, n));
}

}  // namespace

TEST_CASE("log_det_psd is the log determinant; a singular matrix gets a finite floor", "[lib][reduction]") {
  hgp::Rng rng(3, 0);
  const int n = 4;
  const Eigen::MatrixXd c = random_cov(rng, n, 2.0);
  Eigen::MatrixXd factor(n, n);
  CHECK(hgp::log_det_psd(n, c.data(), factor.data()) == Approx(std::log(c.determinant())).epsilon(1e-12));
  Eigen::MatrixXd singular = Eigen::MatrixXd::Zero(n, n);
  singular(0, 0) = 1;
  const double floored = hgp::log_det_psd(n, singular.data(), factor.data());
  CHECK(std::isfinite(floored));
  CHECK(floored < -80);  // (n - 1) log 1e-12
}

TEST_CASE("the Runnalls bound is at least the KL divergence of each merge (Monte Carlo)", "[lib][reduction]") {
  // Random 2-d mixtures of four components; every one of the six possible merges.
  const int n = 2, draws = 40000;
  int informative = 0;
  for (uint64_t trial = 0; trial < 4; ++trial) {
    hgp::Rng rng(100 + trial, 1);
    TestMixture mix(n, 1, 4);
    std::vector<Component> p;
    for (int k = 0; k < 4; ++k) {
      Eigen::VectorXd m(n);
      rng.normals(m.data(), n);
      m *= 1.5;
      const Eigen::MatrixXd c = random_cov(rng, n, 0.5);
      const double w = 0.1 + 0.2 * k;
      mix.add(0, w, m, c);
      p.push_back({w, m, c});
    }
    double total = 0;
    for (const Component& k : p) total += k.w;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        double se = 0;
        const double kl = kl_monte_carlo(p, merged(p, i, j), draws, 7 + trial, &se);
        const double bound = mix.bound(0, i, j) / total;  // the bound for weights summing to 1
        INFO("trial " << trial << " pair " << i << "," << j << ": KL " << kl << " +- " << se << ", bound " << bound);
        CHECK(kl - 4 * se <= bound);
        CHECK(bound >= 0);
        if (kl > 10 * se) ++informative;
      }
  }
  CHECK(informative >= 12);  // most merges change the mixture measurably: the check has teeth
}

TEST_CASE("the reduction merges the pair of least bound, and that merge loses least (Monte Carlo)",
          "[lib][reduction]") {
  // Two nearly coincident components, two far apart: merging the close pair loses almost
  // nothing, any other merge a lot.
  const int n = 2;
  hgp::Rng rng(5, 2);
  TestMixture mix(n, 1, 4);
  std::vector<Component> p;
  const Eigen::MatrixXd c0 = random_cov(rng, n, 0.3), c1 = random_cov(rng, n, 0.3), c2 = random_cov(rng, n, 0.3);
  const Eigen::Vector2d a(0, 0), b(0.05, -0.02), far1(3, 1), far2(-2, 3);
  const std::vector<Component> input = {{0.2, far1, c2}, {0.3, a, c0}, {0.25, far2, c1}, {0.25, b, c0 * 1.1}};
  for (const Component& k : input) {
    mix.add(0, k.w, k.m, k.c);
    p.push_back(k);
  }
  double best_kl = INFINITY;
  std::pair<int, int> best_pair{-1, -1};
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      double se = 0;
      const double kl = kl_monte_carlo(p, merged(p, i, j), 40000, 11, &se);
      if (kl < best_kl) {
        best_kl = kl;
        best_pair = {i, j};
      }
    }
  REQUIRE(best_pair == std::make_pair(1, 3));
  REQUIRE(mix.reduce(3) == 1);
  REQUIRE(mix.count[0] == 3);
  // Slots 0 and 2 unchanged; the merged pair in slot 1 (the lower), slot 3 gone.
  CHECK(mix.m(0, 0) == far1);
  CHECK(mix.m(0, 2) == far2);
  const std::vector<Component> expected = merged(p, 1, 3);
  CHECK(mix.weight[1] == Approx(0.55));
  CHECK((mix.m(0, 1) - expected.back().m).norm() < 1e-14);
  CHECK((mix.c(0, 1) - expected.back().c).norm() < 1e-14);
}

TEST_CASE("a reduction keeps each group's moments and never merges across groups", "[lib][reduction]") {
  const int n = 3;
  hgp::Rng rng(21, 3);
  TestMixture mix(n, 3, 5);
  std::vector<std::vector<Component>> groups(3);
  for (int g = 0; g < 3; ++g)
    for (int k = 0; k < (g == 1 ? 1 : 4); ++k) {
      Eigen::VectorXd m(n);
      rng.normals(m.data(), n);
      const Eigen::MatrixXd c = random_cov(rng, n, 0.2 + 0.1 * k);
      const double w = 0.05 + 0.1 * k + 0.01 * g;
      mix.add(g, w, m, c);
      groups[g].push_back({w, m, c});
    }
  // A copy of group 0's first component in group 2: the cheapest pair of all, but across groups.
  mix.add(2, 0.3, groups[0][0].m, groups[0][0].c);
  groups[2].push_back({0.3, groups[0][0].m, groups[0][0].c});
  // Budget 3 = one per group: each group becomes its moment match.
  const int merges = mix.reduce(3);
  CHECK(merges == 3 + 4);
  for (int g = 0; g < 3; ++g) {
    REQUIRE(mix.count[g] == 1);
    std::vector<double> w, m, c;
    for (const Component& k : groups[g]) {
      w.push_back(k.w);
      m.insert(m.end(), k.m.data(), k.m.data() + n);
      c.insert(c.end(), k.c.data(), k.c.data() + n * n);
    }
    Eigen::VectorXd mean(n);
    Eigen::MatrixXd cov(n, n);
    hgp::merge_gaussians(n, int(w.size()), w.data(), m.data(), c.data(), mean.data(), cov.data());
    double total = 0;
    for (double v : w) total += v;
    CHECK(mix.weight[mix.slot(g, 0)] == Approx(total).epsilon(1e-14));
    CHECK((mix.m(g, 0) - mean).cwiseAbs().maxCoeff() < 1e-13);
    CHECK((mix.c(g, 0) - cov).cwiseAbs().maxCoeff() < 1e-13);
  }
}

TEST_CASE("a reduction within budget does nothing; one that cannot meet it stops at one per group",
          "[lib][reduction]") {
  const int n = 2;
  hgp::Rng rng(8, 4);
  TestMixture mix(n, 2, 3);
  for (int g = 0; g < 2; ++g)
    for (int k = 0; k < 2; ++k) {
      Eigen::VectorXd m(n);
      rng.normals(m.data(), n);
      mix.add(g, 0.25, m, random_cov(rng, n, 1));
    }
  const std::vector<double> before = mix.mean;
  CHECK(mix.reduce(4) == 0);
  CHECK(mix.mean == before);
  CHECK(mix.reduce(1) == 2);  // one per group is as far as it goes
  CHECK(mix.count[0] == 1);
  CHECK(mix.count[1] == 1);
}
