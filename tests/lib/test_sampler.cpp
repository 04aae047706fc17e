// Tests of the seeded generator: determinism per (seed, stream), calls that concatenate,
// independence of streams, and that the normals are standard normal: moments, binned
// and empirical distribution, and tails.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "sampler.hpp"
#include "ziggurat.hpp"

namespace {

// P(Z <= z) for a standard normal, in long double.
double precise_normal_cdf(double z) { return double(0.5L * std::erfc(-(long double)(z) / std::sqrt(2.0L))); }
// P(|Z| > t).
double two_sided_tail(double t) { return double(std::erfc((long double)(t) / std::sqrt(2.0L))); }

std::vector<double> draw(uint64_t seed, uint64_t stream, size_t count) {
  std::vector<double> z(count);
  hgp::Rng rng(seed, stream);
  rng.normals(z.data(), z.size());
  return z;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  double ab = 0, aa = 0, bb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ab += a[i] * b[i];
    aa += a[i] * a[i];
    bb += b[i] * b[i];
  }
  return ab / std::sqrt(aa * bb);
}

}  // namespace

TEST_CASE("same seed and stream give the same numbers, others differ", "[lib][sampler]") {
  hgp::Rng a(42, 3), b(42, 3), c(42, 4), d(43, 3);
  int same_c = 0, same_d = 0;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.next_u64();
    CHECK(x == b.next_u64());
    same_c += x == c.next_u64();
    same_d += x == d.next_u64();
  }
  CHECK(same_c == 0);
  CHECK(same_d == 0);
  const std::vector<double> n1 = draw(7, 7, 1001), n2 = draw(7, 7, 1001);
  CHECK(std::memcmp(n1.data(), n2.data(), n1.size() * sizeof(double)) == 0);
  const std::vector<double> other_stream = draw(7, 8, 1001), other_seed = draw(8, 7, 1001);
  int same_stream = 0, same_seed = 0;
  for (size_t i = 0; i < n1.size(); ++i) {
    same_stream += n1[i] == other_stream[i];
    same_seed += n1[i] == other_seed[i];
  }
  CHECK(same_stream == 0);
  CHECK(same_seed == 0);
}

TEST_CASE("normals from calls of any lengths concatenate to one call's", "[lib][sampler]") {
  const size_t total = 20000;
  const std::vector<double> whole = draw(11, 2, total);
  std::vector<double> pieces(total);
  hgp::Rng rng(11, 2);
  size_t done = 0;
  for (size_t length = 0; done < total; ++length) {  // lengths 0, 1, 2, ... then the rest
    const size_t n = std::min(length, total - done);
    rng.normals(pieces.data() + done, n);
    done += n;
  }
  CHECK(std::memcmp(whole.data(), pieces.data(), total * sizeof(double)) == 0);
  // Both generators end in the same state.
  hgp::Rng after_whole(11, 2);
  std::vector<double> scratch(total);
  after_whole.normals(scratch.data(), total);
  CHECK(after_whole.next_u64() == rng.next_u64());
}

TEST_CASE("uniforms are in (0,1) with mean 1/2", "[lib][sampler]") {
  hgp::Rng rng(123, 0);
  const int count = 1000000;
  double u_sum = 0, u_min = 1, u_max = 0;
  for (int i = 0; i < count; ++i) {
    const double u = rng.uniform_open();
    u_sum += u;
    u_min = std::fmin(u_min, u);
    u_max = std::fmax(u_max, u);
  }
  CHECK(u_min > 0);
  CHECK(u_max < 1);
  CHECK(std::fabs(u_sum / count - 0.5) < 5 * std::sqrt(1.0 / 12 / count));
}

// Bounds are 5 standard errors of each statistic for a standard normal sample.
TEST_CASE("normals have the standard normal's mean, variance, skewness and kurtosis", "[lib][sampler]") {
  const size_t count = 1000000;
  const std::vector<double> z = draw(123, 1, count);
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  for (double v : z) {
    const double v2 = v * v;
    m1 += v;
    m2 += v2;
    m3 += v2 * v;
    m4 += v2 * v2;
  }
  const double n = double(count);
  m1 /= n;
  m2 /= n;
  m3 /= n;
  m4 /= n;
  CHECK(std::fabs(m1) < 5 * std::sqrt(1 / n));
  CHECK(std::fabs(m2 - 1) < 5 * std::sqrt(2 / n));   // Var z^2 = 2
  CHECK(std::fabs(m3) < 5 * std::sqrt(15 / n));      // Var z^3 = 15
  CHECK(std::fabs(m4 - 3) < 5 * std::sqrt(96 / n));  // Var z^4 = 105 - 9
}

TEST_CASE("normals pass chi-square on 0.1-wide bins and Kolmogorov-Smirnov", "[lib][sampler]") {
  const size_t count = 1000000;
  std::vector<double> z = draw(2024, 5, count);
  // 80 bins on [-4, 4) and the two tails: at least ~16 expected per bin.
  const int bins = 82;
  std::vector<double> observed(bins, 0.0);
  for (double v : z) {
    const int bin = v < -4 ? 0 : v >= 4 ? bins - 1 : 1 + std::min(79, int(std::floor((v + 4) * 10)));
    observed[size_t(bin)] += 1;
  }
  double chi2 = 0;
  for (int b = 0; b < bins; ++b) {
    const double lo = b == 0 ? -INFINITY : -4 + 0.1 * (b - 1);
    const double hi = b == bins - 1 ? INFINITY : -4 + 0.1 * b;
    const double expected = count * (precise_normal_cdf(hi) - precise_normal_cdf(lo));
    chi2 += (observed[size_t(b)] - expected) * (observed[size_t(b)] - expected) / expected;
  }
  const double dof = bins - 1;
  INFO("chi-square " << chi2 << " on " << dof << " degrees of freedom");
  CHECK(chi2 < dof + 5 * std::sqrt(2 * dof));  // p ~ 1e-5
  std::sort(z.begin(), z.end());
  double ks = 0;
  for (size_t i = 0; i < count; ++i) {
    const double p = precise_normal_cdf(z[i]);
    ks = std::max({ks, std::fabs(p - double(i) / count), std::fabs(double(i + 1) / count - p)});
  }
  INFO("Kolmogorov-Smirnov D " << ks);
  CHECK(ks * std::sqrt(double(count)) < 2.7);  // p ~ 1e-6
}

TEST_CASE("normals have the standard normal's tails, beyond the ziggurat's base too", "[lib][sampler]") {
  const size_t count = 10000000, chunk = 100000;
  const double r = hgp::Ziggurat::kTailStart;
  std::vector<double> z(chunk);
  hgp::Rng rng(99, 0);
  double beyond_3 = 0, beyond_r = 0, beyond_4 = 0, excess_beyond_r = 0, largest = 0;
  for (size_t done = 0; done < count; done += chunk) {
    rng.normals(z.data(), chunk);
    for (double v : z) {
      const double a = std::fabs(v);
      beyond_3 += a > 3;
      beyond_4 += a > 4;
      if (a > r) {
        beyond_r += 1;
        excess_beyond_r += a - r;
      }
      largest = std::max(largest, a);
    }
  }
  const double n = double(count);
  for (const auto& check : {std::make_pair(3.0, beyond_3), std::make_pair(r, beyond_r), std::make_pair(4.0, beyond_4)}) {
    const double p = two_sided_tail(check.first);
    INFO("P(|z| > " << check.first << "): " << check.second / n << ", expected " << p);
    CHECK(std::fabs(check.second - n * p) < 5 * std::sqrt(n * p * (1 - p)));
  }
  CHECK(two_sided_tail(4.0) == Approx(6.334e-5).epsilon(1e-3));
  // Mean excess beyond r: E[|z| - r | |z| > r] = phi(r) / Q(r) - r, about 0.245; the
  // excess's standard deviation is below 0.25.
  const double phi = std::exp(-r * r / 2) / std::sqrt(2 * M_PI), q = two_sided_tail(r) / 2;
  const double expected_excess = phi / q - r;
  INFO("mean excess beyond r " << excess_beyond_r / beyond_r << ", expected " << expected_excess);
  CHECK(std::fabs(excess_beyond_r / beyond_r - expected_excess) < 5 * 0.25 / std::sqrt(beyond_r));
  CHECK(largest > 4.5);   // P(max of 1e7 below 4.5) ~ e^-68
  CHECK(largest < 8.7);   // P(|z| > 8.7) ~ 3e-18 per draw
}

TEST_CASE("adjacent seeds and streams are uncorrelated, and so are successive draws", "[lib][sampler]") {
  const size_t count = 1000000;
  const double bound = 5 / std::sqrt(double(count));
  const std::vector<double> a = draw(1000, 0, count), b = draw(1001, 0, count), c = draw(1000, 1, count);
  CHECK(std::fabs(correlation(a, b)) < bound);
  CHECK(std::fabs(correlation(a, c)) < bound);
  const std::vector<double> head(a.begin(), a.end() - 1), tail(a.begin() + 1, a.end());
  CHECK(std::fabs(correlation(head, tail)) < bound);
  // Squares too: a shared layer choice would correlate magnitudes, not signs.
  std::vector<double> a2(count), c2(count);
  for (size_t i = 0; i < count; ++i) {
    a2[i] = a[i] * a[i] - 1;
    c2[i] = c[i] * c[i] - 1;
  }
  CHECK(std::fabs(correlation(a2, c2)) < bound);
}
