// Tests of the linearised propagation (HGP_PROPAGATE_LINEARISED): gp_linearise gives
// gp_predict's mean and variance at the point bit for bit and the Jacobian of that mean
// (against central differences), the same bits on every kernel path, with inducing counts
// that are and are not a multiple of the vector padding, the outputs' substitutions
// interleaved (m <= kFactorsByOutputMaxInducing) or one at a time; linearised_moments gives the
// exact moments of a linear map; a rollout through GPs with constant means (where the
// first order is exact) equals the UT's with the variance at the centre, resets and guard
// splits included; the request's propagation is validated and reported.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "gp_predict.hpp"
#include "gp_reference.hpp"
#include "hgp/hgp.h"
#include "linearised_propagation.hpp"
#include "test_support.hpp"

namespace {

// spec's view with the arrays for gp_linearise the loader derives (64-byte aligned, as the
// loader's).
struct LinearisableView {
  explicit LinearisableView(const hgp::GpSpec& spec)
      : view(hgp_test::gp_view(spec)), derived(hgp::linearise_arrays_doubles(view) * sizeof(double)) {
    hgp::derive_linearise_arrays(&view, reinterpret_cast<double*>(derived.data));
  }
  hgp::GpView view;
  hgp_test::AlignedBuffer derived;
};

}  // namespace

TEST_CASE("gp_linearise: gp_predict's mean and variance bit for bit, and the mean's Jacobian",
          "[lib][gp][linearised]") {
  struct Shape {
    int n_in, n_out, m;
  };
  for (const Shape shape : {Shape{5, 3, 12}, Shape{21, 14, 32}, Shape{2, 2, 3}, Shape{3, 2, 70}}) {
    INFO("n_in " << shape.n_in << ", n_out " << shape.n_out << ", m " << shape.m);
    const bool interleaved = shape.m <= hgp::kFactorsByOutputMaxInducing;  // else one output at a time
    const hgp::GpSpec spec = hgp_test::random_gp_spec(shape.n_in, shape.n_out, shape.m, 42);
    const LinearisableView linearisable(spec);
    const hgp::GpView& view = linearisable.view;
    CHECK((view.factors_by_output != nullptr) == interleaved);
    const size_t bytes = std::max(hgp::gp_predict_scratch_bytes(shape.n_in, shape.m, 3),
                                  hgp::gp_linearise_scratch_bytes(shape.n_in, shape.m, shape.n_out));
    hgp_test::AlignedBuffer memory(bytes);
    hgp::ScratchArena scratch(memory.data, memory.size);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    const int n_in = shape.n_in, n_out = shape.n_out;
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<double> x(n_in);
      for (double& v : x) v = u(rng);
      std::vector<double> mean(n_out), var(n_out);
      REQUIRE(hgp::gp_predict(view, x.data(), 1, true, mean.data(), var.data(), scratch));
      std::vector<double> first_jacobian;
      for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
        INFO("path " << path->path);
        // Rows of the padded stride the propagation uses, its padding first not zero.
        const int stride = hgp::padded_points(n_out);
        std::vector<double> lin_mean(n_out), lin_var(n_out), padded_jacobian(size_t(stride) * n_in, -1);
        REQUIRE(hgp::gp_linearise_on(*path, view, x.data(), true, lin_mean.data(), padded_jacobian.data(),
                                     stride, lin_var.data(), scratch));
        CHECK(scratch.used() == 0);
        std::vector<double> jacobian(size_t(n_out) * n_in);
        for (int i = 0; i < n_in; ++i)
          for (int d = 0; d < stride; ++d) {
            if (d < n_out) jacobian[size_t(i) * n_out + d] = padded_jacobian[size_t(i) * stride + d];
            else CHECK(padded_jacobian[size_t(i) * stride + d] == 0);
          }
        // The same rows at the unpadded stride.
        std::vector<double> unpadded(size_t(n_out) * n_in, -1);
        REQUIRE(hgp::gp_linearise_on(*path, view, x.data(), true, lin_mean.data(), unpadded.data(), n_out,
                                     lin_var.data(), scratch));
        CHECK(unpadded == jacobian);
        for (int d = 0; d < n_out; ++d) {
          CHECK(lin_mean[d] == mean[d]);
          CHECK(lin_var[d] == var[d]);
        }
        if (first_jacobian.empty()) first_jacobian = jacobian;
        CHECK(jacobian == first_jacobian);
      }
      // Central differences of gp_predict's mean, steps of 1e-5 of each lengthscale.
      for (int i = 0; i < n_in; ++i) {
        std::vector<double> plus = x, minus = x, mean_plus(n_out), mean_minus(n_out);
        for (int d = 0; d < n_out; ++d) {
          const double h = 1e-5 * spec.lengthscale[size_t(d) * n_in + i];
          plus[i] = x[i] + h;
          minus[i] = x[i] - h;
          REQUIRE(hgp::gp_predict(view, plus.data(), 1, false, mean_plus.data(), nullptr, scratch));
          REQUIRE(hgp::gp_predict(view, minus.data(), 1, false, mean_minus.data(), nullptr, scratch));
          const double numeric = (mean_plus[d] - mean_minus[d]) / (2 * h);
          const double scale = std::sqrt(spec.signal_var[d]) / spec.lengthscale[size_t(d) * n_in + i];
          CHECK_THAT(first_jacobian[size_t(i) * n_out + d], Catch::Matchers::WithinAbs(numeric, 1e-6 * scale));
        }
      }
    }
  }
}

TEST_CASE("gp_linearise reports too-small scratch instead of overrunning", "[lib][gp][linearised]") {
  const hgp::GpSpec spec = hgp_test::random_gp_spec(3, 2, 8, 1);
  const LinearisableView linearisable(spec);
  const hgp::GpView& view = linearisable.view;
  hgp_test::AlignedBuffer memory(hgp::gp_linearise_scratch_bytes(3, 8, 2) - 64);
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> x(3, 0.1), mean(2), jacobian(6), var(2);
  CHECK_FALSE(hgp::gp_linearise(view, x.data(), true, mean.data(), jacobian.data(), 2, var.data(), scratch));
}

TEST_CASE("linearised_moments are the exact moments of a linear map, the same bits on every kernel path",
          "[lib][linearised]") {
  struct Shape {
    int n, d;
  };
  for (const Shape shape : {Shape{3, 5}, Shape{14, 21}, Shape{2, 3}, Shape{9, 12}}) {
    const int n = shape.n, d = shape.d;
    INFO("n " << n << ", d " << d);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> z(0, 1);
    Eigen::MatrixXd a(d, d), jacobian(n, d);
    for (int r = 0; r < d; ++r)
      for (int c = 0; c < d; ++c) a(r, c) = z(rng);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < d; ++c) jacobian(r, c) = z(rng);
    const Eigen::MatrixXd covariance = a * a.transpose() + Eigen::MatrixXd::Identity(d, d);
    const Eigen::MatrixXd factor = covariance.llt().matrixL();  // column-major, lower
    Eigen::VectorXd mu(d), gp_mean(n);
    for (int r = 0; r < d; ++r) mu(r) = z(rng);
    for (int r = 0; r < n; ++r) gp_mean(r) = z(rng);
    // gp_linearise's layout: row k = d mean / dx_k of every output, zeros to the padded stride.
    const int stride = hgp::padded_points(n);
    hgp_test::AlignedBuffer jacobian_memory(sizeof(double) * hgp::linearised_jacobian_doubles(size_t(n), size_t(d)));
    double* jacobian_rows = reinterpret_cast<double*>(jacobian_memory.data);
    for (int k = 0; k < d; ++k)
      for (int r = 0; r < stride; ++r) jacobian_rows[size_t(k) * stride + r] = r < n ? jacobian(r, k) : 0.0;
    hgp_test::AlignedBuffer scratch(sizeof(double) * hgp::linearised_moments_scratch(size_t(n), size_t(d)));
    for (const bool adds_state : {true, false}) {
      INFO("adds_state " << adds_state);
      Eigen::MatrixXd g = jacobian;
      if (adds_state) g.leftCols(n) += Eigen::MatrixXd::Identity(n, n);
      const Eigen::MatrixXd expected_cov = g * covariance * g.transpose();
      const Eigen::VectorXd expected_mean = adds_state ? Eigen::VectorXd(mu.head(n) + gp_mean) : gp_mean;
      std::vector<double> first_cov;
      for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
        INFO("path " << path->path);
        std::vector<double> mean(n), cov(size_t(n) * n);
        path->linearised_moments(n, d, adds_state, mu.data(), factor.data(), gp_mean.data(), jacobian_rows,
                                 reinterpret_cast<double*>(scratch.data), mean.data(), cov.data());
        for (int r = 0; r < n; ++r) {
          CHECK_THAT(mean[r], Catch::Matchers::WithinAbs(expected_mean(r), 1e-14));
          for (int s = 0; s < n; ++s) {
            CHECK_THAT(cov[size_t(r) * n + s], Catch::Matchers::WithinAbs(expected_cov(r, s), 1e-10 * expected_cov.norm()));
            CHECK(cov[size_t(r) * n + s] == cov[size_t(s) * n + r]);  // symmetric to the bit
          }
        }
        if (first_cov.empty()) first_cov = cov;
        CHECK(cov == first_cov);
      }
    }
  }
}

TEST_CASE("a linearised rollout through constant-mean GPs equals the UT's with centre variance",
          "[lib][rollout][linearised]") {
  // The two-mode model: constant means, so the first order is exact; its guard splits the
  // initial component and the reset map takes one split, with the same guard draws either
  // way (same seed), so the two propagations must agree to rounding.
  hgp_test::LoadedModel loaded(hgp_test::two_mode_spec({1.0, 0.0}));
  REQUIRE(loaded.status == HGP_OK);
  hgp_test::RolloutRunner ut(loaded.model, hgp_limits{6, 2, 400});
  hgp_test::RolloutRunner linear(loaded.model, hgp_limits{6, 2, 400});
  for (hgp_test::RolloutRunner* r : {&ut, &linear}) {
    REQUIRE(r->create_status == HGP_OK);
    r->x0_mean = {-0.6};
    r->x0_cov = {0.25};
    r->S = {1e-2};
    r->request.initial_mode = 0;
    r->request.seed = 9;
  }
  ut.request.variance_at_centre = HGP_PROPAGATE_CENTRE_VARIANCE;
  linear.request.variance_at_centre = HGP_PROPAGATE_LINEARISED;
  REQUIRE(ut.run() == HGP_OK);
  REQUIRE(linear.run() == HGP_OK);
  CHECK(linear.stats.variance_at_centre_used == HGP_PROPAGATE_LINEARISED);
  CHECK(ut.stats.segments_max == 2);  // the guard split a component: a reset was taken
  for (int t = 0; t <= 6; ++t) {
    REQUIRE(linear.result.n_components[t] == ut.result.n_components[t]);
    for (int c = 0; c < ut.result.n_components[t]; ++c) {
      CHECK(linear.mode(t, c) == ut.mode(t, c));
      CHECK(linear.weight(t, c) == ut.weight(t, c));
      CHECK_THAT(linear.mean(t, c, 0), Catch::Matchers::WithinAbs(ut.mean(t, c, 0), 1e-12));
      CHECK_THAT(linear.cov(t, c, 0, 0), Catch::Matchers::WithinRel(ut.cov(t, c, 0, 0), 1e-10));
    }
  }
  linear.request.variance_at_centre = HGP_PROPAGATE_LINEARISED + 1;
  CHECK(linear.run() == HGP_ERR_BAD_REQUEST);
  linear.request.variance_at_centre = -1;
  CHECK(linear.run() == HGP_ERR_BAD_REQUEST);
}
