// Tests of gp_predict: the batched GEMM/TRSM evaluation equals a direct evaluation of
// the model_spec.hpp formulas point by point (explicit distances, explicit
// triangular solves), for random GP arrays with distinct per-output lengthscales
// and inducing points (also at the arm's shape, and with the variance at the first k
// points only); noise handling; batch independence; the accuracy of the kernel's exp.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "gp_predict.hpp"
#include "gp_reference.hpp"
#include "test_support.hpp"

TEST_CASE("batched sparse GP prediction equals the direct formulas", "[lib][gp]") {
  const int n_in = 5, n_out = 3, m = 12, points = 11;
  const hgp::GpSpec spec = hgp_test::random_gp_spec(n_in, n_out, m, 42);
  const hgp::GpView view = hgp_test::gp_view(spec);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<double> q(size_t(n_in) * points);
  for (double& v : q) v = u(rng);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(n_in, m, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> mean(n_out * points), var(n_out * points), noisy(n_out * points), mean_only(n_out * points);
  REQUIRE(hgp::gp_predict(view, q.data(), points, false, mean.data(), var.data(), scratch));
  REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean.data(), noisy.data(), scratch));
  REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean_only.data(), nullptr, scratch));
  CHECK(scratch.used() == 0);
  CHECK(scratch.high_water() <= hgp::gp_predict_scratch_bytes(n_in, m, points));
  for (int p = 0; p < points; ++p)
    for (int d = 0; d < n_out; ++d) {
      double dm, dv;
      hgp_test::direct_gp_predict(view, q.data() + p * n_in, d, &dm, &dv);
      CHECK_THAT(mean[p * n_out + d], Catch::Matchers::WithinAbs(dm, 1e-12));
      CHECK(mean_only[p * n_out + d] == mean[p * n_out + d]);
      CHECK_THAT(var[p * n_out + d], Catch::Matchers::WithinAbs(dv, 1e-12));
      CHECK_THAT(noisy[p * n_out + d] - var[p * n_out + d],
                 Catch::Matchers::WithinAbs(spec.noise_var[d], 1e-15));
    }
  // One point at a time gives the same numbers as the batch (to rounding: the batch is
  // centred on its first point).
  for (int p = 0; p < points; ++p) {
    std::vector<double> m1(n_out), v1(n_out);
    REQUIRE(hgp::gp_predict(view, q.data() + p * n_in, 1, true, m1.data(), v1.data(), scratch));
    for (int d = 0; d < n_out; ++d) {
      CHECK_THAT(m1[d], Catch::Matchers::WithinAbs(mean[p * n_out + d], 1e-12));
      CHECK_THAT(v1[d], Catch::Matchers::WithinAbs(noisy[p * n_out + d], 1e-12));
    }
  }
}

TEST_CASE("gp_predict reports too-small scratch instead of overrunning", "[lib][gp]") {
  const hgp::GpSpec spec = hgp_test::random_gp_spec(3, 2, 8, 1);
  const hgp::GpView view = hgp_test::gp_view(spec);
  hgp_test::AlignedBuffer memory(256);
  hgp::ScratchArena scratch(memory.data, 256);
  std::vector<double> q(3 * 4, 0.1), mean(2 * 4), var(2 * 4);
  CHECK_FALSE(hgp::gp_predict(view, q.data(), 4, true, mean.data(), var.data(), scratch));
}

TEST_CASE("far from the inducing points the prediction reverts to the prior", "[lib][gp]") {
  const hgp::GpSpec spec = hgp_test::constant_gp(4, {1.5, -2.0}, 0.3, 0.01);
  const hgp::GpView view = hgp_test::gp_view(spec);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(4, 1, 1));
  hgp::ScratchArena scratch(memory.data, memory.size);
  const double x[4] = {0.1, 0.2, -0.3, 0.4};
  double mean[2], var[2];
  REQUIRE(hgp::gp_predict(view, x, 1, true, mean, var, scratch));
  CHECK(mean[0] == 1.5);
  CHECK(mean[1] == -2.0);
  CHECK(var[0] == 0.3 + 0.01);
  CHECK(var[1] == 0.3 + 0.01);
}

TEST_CASE("gp_predict at the arm's shape equals the direct formulas, with any count of variance points",
          "[lib][gp]") {
  // 21 inputs, 14 outputs with their own lengthscales and inducing points, 43 points
  // (5 lanes of padding at 8), and m = 37 so the row blocking of the solves has a
  // remainder in every lane grouping.
  const int n_in = 21, n_out = 14, m = 37, points = 43;
  const hgp::GpSpec spec = hgp_test::random_gp_spec(n_in, n_out, m, 77);
  const hgp::GpView view = hgp_test::gp_view(spec);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<double> q(size_t(n_in) * points);
  for (double& v : q) v = u(rng);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(n_in, m, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> mean(n_out * points), var(n_out * points);
  REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch));
  CHECK(scratch.high_water() <= hgp::gp_predict_scratch_bytes(n_in, m, points));
  double max_mean = 0, max_var = 0;
  for (int p = 0; p < points; ++p)
    for (int d = 0; d < n_out; ++d) {
      double dm, dv;
      hgp_test::direct_gp_predict(view, q.data() + p * n_in, d, &dm, &dv);
      max_mean = std::max(max_mean, std::fabs(mean[p * n_out + d] - dm));
      max_var = std::max(max_var, std::fabs(var[p * n_out + d] - spec.noise_var[d] - dv));
    }
  CHECK(max_mean < 1e-12);
  CHECK(max_var < 1e-12);
  // The variance of the first k points only: the same bits (each point is one lane
  // doing the same operations), the other points untouched.
  for (int k : {0, 1, 2, 7, 8, 9, 31, 32, 33, 42, 43}) {
    std::vector<double> mean_k(n_out * points), var_k(n_out * points, -7.0);
    REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean_k.data(), var_k.data(), scratch, k));
    CHECK(mean_k == mean);
    int same = 0, untouched = 0;
    for (int p = 0; p < points; ++p)
      for (int d = 0; d < n_out; ++d) {
        same += p < k && var_k[p * n_out + d] == var[p * n_out + d];
        untouched += p >= k && var_k[p * n_out + d] == -7.0;
      }
    CHECK(same == k * n_out);
    CHECK(untouched == (points - k) * n_out);
  }
}

TEST_CASE("the kernel's exp is within 2 ulp of std::exp, exactly 1 at 0 and 0 below -708",
          "[lib][gp]") {
  // One input, lengthscale 1, one inducing point at 0 with weight 1, the first query at
  // 0: the mean at q is exactly the kernel's exp(-q^2 / 2), and q = k / 64 keeps q^2 / 2
  // exact, so the only rounding left is the exp's.
  hgp::GpSpec g = hgp_test::constant_gp(1, {0.0}, 1.0, 0.0);
  g.inducing = {0.0};
  g.weights = {1.0};
  const hgp::GpView view = hgp_test::gp_view(g);
  const int points = 4001;
  std::vector<double> q(points), mean(points);
  for (int p = 0; p < points; ++p) q[p] = p / 64.0;  // -q^2/2 from 0 down to -1953
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(1, 1, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  REQUIRE(hgp::gp_predict(view, q.data(), points, false, mean.data(), nullptr, scratch));
  CHECK(mean[0] == 1.0);
  double max_ulp = 0;
  int zero_below = 0, below = 0;
  for (int p = 1; p < points; ++p) {
    const double x = -0.5 * q[p] * q[p];
    if (x < -708) {
      ++below;
      zero_below += mean[p] == 0.0;
      continue;
    }
    const double ref = std::exp(x);
    const double ulp = std::nextafter(ref, 2 * ref) - ref;
    max_ulp = std::max(max_ulp, std::fabs(mean[p] - ref) / ulp);
  }
  CHECK(max_ulp <= 2.0);
  CHECK(below > 0);
  CHECK(zero_below == below);
}
