// The closed-form cost moments (expected_cost.hpp) against Monte Carlo from the same
// Gaussian mixture: E c and E c^2 of the quadratic cost on (x, u) and of the saturating
// cost on x, within 5 Monte Carlo standard errors (seeded).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "expected_cost.hpp"

namespace {

struct CostComponent {
  double weight;
  std::vector<double> mean, cov, lower;  // cov row-major, lower its Cholesky factor
};

std::vector<double> cholesky(int d, const std::vector<double>& a) {
  std::vector<double> l(size_t(d) * d, 0.0);
  for (int j = 0; j < d; ++j) {
    double s = a[size_t(j) * d + j];
    for (int k = 0; k < j; ++k) s -= l[size_t(j) * d + k] * l[size_t(j) * d + k];
    l[size_t(j) * d + j] = std::sqrt(s);
    for (int i = j + 1; i < d; ++i) {
      double t = a[size_t(i) * d + j];
      for (int k = 0; k < j; ++k) t -= l[size_t(i) * d + k] * l[size_t(j) * d + k];
      l[size_t(i) * d + j] = t / l[size_t(j) * d + j];
    }
  }
  return l;
}

// A random SPD matrix A A' / d + floor I.
std::vector<double> random_spd(int d, double scale, double floor, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::vector<double> a(size_t(d) * d), out(size_t(d) * d, 0.0);
  for (double& v : a) v = normal(rng);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j) {
      double s = 0;
      for (int k = 0; k < d; ++k) s += a[size_t(i) * d + k] * a[size_t(j) * d + k];
      out[size_t(i) * d + j] = scale * s / d + (i == j ? floor : 0.0);
    }
  return out;
}

std::vector<CostComponent> random_mixture(int d, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::vector<CostComponent> mix(3);
  const double weights[3] = {0.5, 0.3, 0.2};
  for (int c = 0; c < 3; ++c) {
    mix[size_t(c)].weight = weights[c];
    for (int i = 0; i < d; ++i) mix[size_t(c)].mean.push_back(0.8 * normal(rng));
    mix[size_t(c)].cov = random_spd(d, 0.3, 0.02, rng);
    mix[size_t(c)].lower = cholesky(d, mix[size_t(c)].cov);
  }
  return mix;
}

struct MonteCarlo {
  double mean_c = 0, mean_c2 = 0, se_c = 0, se_c2 = 0;
};

// Samples of cost(z) from the mixture.
template <typename Cost>
MonteCarlo monte_carlo(const std::vector<CostComponent>& mix, int d, int samples, uint64_t seed, Cost cost) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0, 1);
  std::vector<double> z(static_cast<size_t>(d)), e(static_cast<size_t>(d));
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (int k = 0; k < samples; ++k) {
    const double pick = uniform(rng);
    size_t c = 0;
    for (double acc = mix[0].weight; c + 1 < mix.size() && pick > acc; acc += mix[++c].weight) {
    }
    for (double& v : e) v = normal(rng);
    for (int i = 0; i < d; ++i) {
      double v = mix[c].mean[size_t(i)];
      for (int j = 0; j <= i; ++j) v += mix[c].lower[size_t(i) * d + j] * e[size_t(j)];
      z[size_t(i)] = v;
    }
    const double value = cost(z.data());
    s1 += value;
    s2 += value * value;
    s3 += value * value * value;
    s4 += value * value * value * value;
  }
  MonteCarlo m;
  m.mean_c = s1 / samples;
  m.mean_c2 = s2 / samples;
  m.se_c = std::sqrt((m.mean_c2 - m.mean_c * m.mean_c) / samples);
  m.se_c2 = std::sqrt((s4 / samples - m.mean_c2 * m.mean_c2) / samples);
  (void)s3;
  return m;
}

}  // namespace

TEST_CASE("the quadratic cost's closed form matches Monte Carlo on a mixture", "[lib][cost]") {
  const int n = 3, nu = 2, d = n + nu;
  std::mt19937_64 rng(11);
  const std::vector<CostComponent> mix = random_mixture(d, rng);
  // blockdiag(Q, R), Q and R SPD; target (x*, u*).
  std::vector<double> weight(size_t(d) * d, 0.0);
  const std::vector<double> q = random_spd(n, 1.0, 0.1, rng), r = random_spd(nu, 0.2, 0.05, rng);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) weight[size_t(i) * d + j] = q[size_t(i) * n + j];
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nu; ++j) weight[size_t(n + i) * d + n + j] = r[size_t(i) * nu + j];
  const std::vector<double> target = {0.3, -0.2, 0.5, 0.1, -0.4};

  std::vector<double> scratch(hgp::expected_cost_scratch(d));
  double first = 0, second = 0;
  for (const CostComponent& c : mix) {
    double f = 0, s = 0;
    hgp::quadratic_cost_moments(d, c.mean.data(), c.cov.data(), target.data(), weight.data(),
                                scratch.data(), &f, &s);
    first += c.weight * f;
    second += c.weight * s;
  }
  const MonteCarlo mc = monte_carlo(mix, d, 400000, 7, [&](const double* z) {
    double value = 0;
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) value += (z[i] - target[size_t(i)]) * weight[size_t(i) * d + j] * (z[j] - target[size_t(j)]);
    return value;
  });
  INFO("closed form " << first << ", " << second << "; MC " << mc.mean_c << " +- " << mc.se_c << ", "
                      << mc.mean_c2 << " +- " << mc.se_c2);
  REQUIRE(mc.se_c > 0);
  CHECK(std::fabs(first - mc.mean_c) < 5 * mc.se_c);
  CHECK(std::fabs(second - mc.mean_c2) < 5 * mc.se_c2);
  // And the standard error is small enough for the check to mean something.
  CHECK(mc.se_c < 0.01 * first);
}

TEST_CASE("the saturating cost's closed form matches Monte Carlo on a mixture", "[lib][cost]") {
  const int n = 4;
  std::mt19937_64 rng(23);
  const std::vector<CostComponent> mix = random_mixture(n, rng);
  const std::vector<double> w = random_spd(n, 2.0, 0.2, rng);
  const std::vector<double> target = {0.2, 0.1, -0.3, 0.4};
  std::vector<double> scratch(hgp::expected_cost_scratch(n));
  double first = 0, second = 0;
  for (const CostComponent& c : mix) {
    double f = 0, s = 0;
    REQUIRE(hgp::saturating_cost_moments(n, c.mean.data(), c.cov.data(), target.data(), w.data(),
                                         scratch.data(), &f, &s));
    first += c.weight * f;
    second += c.weight * s;
  }
  const MonteCarlo mc = monte_carlo(mix, n, 400000, 9, [&](const double* x) {
    double quad = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) quad += (x[i] - target[size_t(i)]) * w[size_t(i) * n + j] * (x[j] - target[size_t(j)]);
    return 1 - std::exp(-0.5 * quad);
  });
  INFO("closed form " << first << ", " << second << "; MC " << mc.mean_c << " +- " << mc.se_c << ", "
                      << mc.mean_c2 << " +- " << mc.se_c2);
  REQUIRE(mc.se_c > 0);
  CHECK(std::fabs(first - mc.mean_c) < 5 * mc.se_c);
  CHECK(std::fabs(second - mc.mean_c2) < 5 * mc.se_c2);
  CHECK(first > 0.05);  // not saturated at 0 or 1, where any formula would agree
  CHECK(first < 0.95);
}

TEST_CASE("the closed forms are exact at a point mass and for a singular weight", "[lib][cost]") {
  // cov = 0: c(mean) exactly, second moment its square.
  const double mean[2] = {1.0, -2.0}, cov[4] = {0, 0, 0, 0}, target[2] = {0.5, 0.0};
  const double q[4] = {2.0, 0.0, 0.0, 0.0};  // PSD, singular
  double scratch[16], f = 0, s = 0;
  hgp::quadratic_cost_moments(2, mean, cov, target, q, scratch, &f, &s);
  CHECK(f == Approx(0.5).epsilon(1e-14));
  CHECK(s == Approx(0.25).epsilon(1e-14));
  REQUIRE(hgp::saturating_cost_moments(2, mean, cov, target, q, scratch, &f, &s));
  CHECK(f == Approx(1 - std::exp(-0.25)).epsilon(1e-14));
  CHECK(s == Approx(std::pow(1 - std::exp(-0.25), 2)).epsilon(1e-13));
}

TEST_CASE("the quadratic cost's moments are the trace formulas for dense and sparse weights", "[lib][cost]") {
  // E c = tr(M S) + r' M r and Var c = 2 tr(M S M S) + 4 r' M S M r, summed directly here;
  // the closed form skips M's zeros, so a dense, a block-diagonal and a diagonal M.
  const int d = 7;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  const std::vector<double> cov = random_spd(d, 1.0, 0.1, rng);
  std::vector<double> mean(d), target(d);
  for (int i = 0; i < d; ++i) {
    mean[size_t(i)] = normal(rng);
    target[size_t(i)] = normal(rng);
  }
  const std::vector<double> dense = random_spd(d, 1.0, 0.2, rng);
  std::vector<double> block(size_t(d) * d, 0.0), diagonal(size_t(d) * d, 0.0);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j) {
      if ((i < 4) == (j < 4)) block[size_t(i) * d + j] = dense[size_t(i) * d + j];
      if (i == j) diagonal[size_t(i) * d + j] = dense[size_t(i) * d + j];
    }
  for (const std::vector<double>* weight : std::vector<const std::vector<double>*>{&dense, &block, &diagonal}) {
    const std::vector<double>& m = *weight;
    std::vector<double> ms(size_t(d) * d, 0.0), r(d), mr(d, 0.0);
    for (int i = 0; i < d; ++i) r[size_t(i)] = mean[size_t(i)] - target[size_t(i)];
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) {
        mr[size_t(i)] += m[size_t(i) * d + j] * r[size_t(j)];
        for (int k = 0; k < d; ++k) ms[size_t(i) * d + j] += m[size_t(i) * d + k] * cov[size_t(k) * d + j];
      }
    double trace = 0, trace_sq = 0, rmr = 0, msm = 0;
    for (int i = 0; i < d; ++i) {
      trace += ms[size_t(i) * d + i];
      rmr += r[size_t(i)] * mr[size_t(i)];
      for (int j = 0; j < d; ++j) {
        trace_sq += ms[size_t(i) * d + j] * ms[size_t(j) * d + i];
        msm += mr[size_t(i)] * cov[size_t(i) * d + j] * mr[size_t(j)];
      }
    }
    const double expected_first = trace + rmr;
    const double expected_second = 2 * trace_sq + 4 * msm + expected_first * expected_first;
    std::vector<double> scratch(hgp::expected_cost_scratch(d));
    double first = 0, second = 0;
    hgp::quadratic_cost_moments(d, mean.data(), cov.data(), target.data(), m.data(), scratch.data(), &first,
                                &second);
    CHECK(first == Approx(expected_first).epsilon(1e-13));
    CHECK(second == Approx(expected_second).epsilon(1e-13));
  }
}
