// Tests of the shared-kernel GP path (shared_kernel.hpp): detection, and the UT
// expectation of the predictive variance by one solve and one Gram matrix against the
// per-point evaluation (two solves per point and output) for GPs built by build_gp_spec
// from data (VFE with inducing points and exact, with a jitter escalation in one
// output), at sigma points on the inducing points (where s_d - |L^-1 k|^2 cancels), between
// them and far away; every kernel path the CPU runs gives the same bits; a model file with
// shared kernels loads onto the shared path and rolls out as the per-output path does.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "gp_predict.hpp"
#include "gp_builder.hpp"
#include "hgp/hgp.h"
#include "model_internal.hpp"
#include "shared_kernel.hpp"
#include "test_support.hpp"
#include "unscented.hpp"

namespace {

using Eigen::MatrixXd;

// n points in n_in dimensions with n_out smooth outputs; one lengthscale set and one set of
// inducing inputs (the first m training inputs, or all of them when m == 0) for every
// output, each output with its own signal and noise variance.
hgp::GpSpec shared_spec(int n_in, int n_out, int n, int m, uint64_t seed, double jitter = 1e-6) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  MatrixXd x(n_in, n), y(n, n_out);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n_in; ++i) x(i, j) = 4 * u(rng) - 2;
  for (int j = 0; j < n; ++j)
    for (int d = 0; d < n_out; ++d) y(j, d) = std::sin(x(d % n_in, j) + d) * (1 + 0.3 * d) + 0.01 * (u(rng) - 0.5);
  hgp::GpBuildInput input;
  input.n_in = n_in;
  input.n_out = n_out;
  input.n_train = n;
  input.inputs = x.data();
  input.targets = y.data();
  input.output_mean.assign(size_t(n_out), 0.1);
  std::vector<double> lengthscale;
  for (int i = 0; i < n_in; ++i) lengthscale.push_back(0.9 + 0.5 * u(rng));
  for (int d = 0; d < n_out; ++d) {
    hgp::GpHyper h;
    h.lengthscale = lengthscale;
    h.signal_var = 0.3 + 2 * u(rng);
    h.noise_var = d == 1 ? 1e-5 : 1e-4 * (1 + u(rng));  // output 1: nearly noise-free
    input.hyper.push_back(h);
  }
  if (m > 0) {
    input.n_inducing = m;
    std::vector<double> z(x.data(), x.data() + size_t(n_in) * m);
    input.inducing.assign(size_t(n_out), z);
    input.method = hgp::SparseMethod::kVfe;
  } else {
    input.n_inducing = n;
  }
  input.jitter = jitter;
  hgp::GpSpec spec;
  std::string error;
  const bool built = hgp::build_gp_spec(input, &spec, &error);
  INFO(error);
  REQUIRE(built);
  return spec;
}

// A view of spec with its shared-kernel arrays derived into `derived`.
hgp::GpView shared_view(const hgp::GpSpec& spec, std::vector<double>* derived) {
  hgp::GpView view = hgp_test::gp_view(spec);
  REQUIRE(hgp::has_shared_kernel(view));
  derived->assign(hgp::shared_kernel_doubles(view), 0.0);
  REQUIRE(hgp::derive_shared_kernel(&view, derived->data()));
  return view;
}

// Sigma points of N(centre, spread^2 I) in n_in dimensions with the default UT.
std::vector<double> sigma_points(const double* centre, int n_in, double spread, hgp::UtWeights* ut) {
  REQUIRE(hgp::ut_weights(n_in, 1, 0, 2, ut));
  std::vector<double> factor(size_t(n_in) * n_in, 0.0), points(size_t(n_in) * (2 * n_in + 1));
  for (int i = 0; i < n_in; ++i) factor[size_t(i) * n_in + i] = spread;
  hgp::ut_sigma_points(*ut, centre, factor.data(), points.data());
  return points;
}

}  // namespace

TEST_CASE("a shared kernel is recognised only when every output has the same lengthscales and inducing inputs",
          "[lib][gp][shared]") {
  hgp::GpSpec spec = shared_spec(3, 4, 60, 16, 1);
  CHECK(hgp::has_shared_kernel(hgp_test::gp_view(spec)));
  hgp::GpSpec other = spec;
  other.lengthscale[size_t(2) * 3 + 1] = std::nextafter(other.lengthscale[size_t(2) * 3 + 1], 10.0);
  CHECK_FALSE(hgp::has_shared_kernel(hgp_test::gp_view(other)));
  other = spec;
  other.inducing[size_t(3) * 3 * 16 + 5] += 1e-12;
  CHECK_FALSE(hgp::has_shared_kernel(hgp_test::gp_view(other)));
  hgp::GpSpec one = shared_spec(3, 1, 60, 16, 1);
  CHECK_FALSE(hgp::has_shared_kernel(hgp_test::gp_view(one)));  // nothing to share
}

TEST_CASE("the shared-kernel and symmetric-pair variance expectations equal the per-point evaluation, also where it cancels",
          "[lib][gp][shared]") {
  const int n_in = 5, n_out = 6;
  for (const int m : {24, 0}) {  // VFE with 24 inducing points; exact on 40 points
    const hgp::GpSpec spec = shared_spec(n_in, n_out, 40, m, 7);
    std::vector<double> derived;
    const hgp::GpView shared = shared_view(spec, &derived);
    const hgp::GpView per_output = hgp_test::gp_view(spec);  // no derived arrays
    const int m_used = spec.n_inducing;
    INFO("inducing points " << m_used);
    const int points = 2 * n_in + 1;
    hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(n_in, m_used, points, n_out));
    hgp::ScratchArena scratch(memory.data, memory.size);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-2, 2);
    double worst_var = 0, worst_mean = 0;
    for (int trial = 0; trial < 60; ++trial) {
      std::vector<double> centre(n_in);
      const double* z = spec.inducing.data() + size_t(trial % m_used) * n_in;
      for (int i = 0; i < n_in; ++i) centre[i] = trial < 20 ? z[i] : trial < 40 ? u(rng) : 6 * u(rng);
      const double spread = trial % 3 == 0 ? 1e-6 : trial % 3 == 1 ? 0.05 : 0.5;
      hgp::UtWeights ut;
      const std::vector<double> q = sigma_points(centre.data(), n_in, spread, &ut);
      std::vector<double> weights(points), centre_only(points, 0.0);
      for (int p = 0; p < points; ++p) weights[p] = p == 0 ? ut.mean_centre : ut.other;
      centre_only[0] = 1;
      for (const std::vector<double>* w : {&weights, &centre_only}) {
        // The reference: every point as given, each output on its own (two solves per
        // point and output); against it the shared path and the per-output path, each
        // with the sigma points as given and as symmetric pairs.
        std::vector<double> mean_ref(n_out * points), var_ref(n_out);
        REQUIRE(hgp::gp_predict_expected(per_output, q.data(), points, 0, w->data(), true, mean_ref.data(),
                                         var_ref.data(), scratch));
        for (const hgp::GpView* view : {&shared, &per_output})
          for (const int pairs : {0, n_in}) {
            std::vector<double> mean(n_out * points), var(n_out);
            REQUIRE(hgp::gp_predict_expected(*view, q.data(), points, pairs, w->data(), true, mean.data(),
                                             var.data(), scratch));
            for (int d = 0; d < n_out; ++d) {
              worst_var = std::fmax(worst_var, std::fabs(var[d] - var_ref[d]) / spec.signal_var[d]);
              for (int p = 0; p < points; ++p)
                worst_mean = std::fmax(worst_mean, std::fabs(mean[p * n_out + d] - mean_ref[p * n_out + d]) /
                                                       (1 + std::fabs(mean_ref[p * n_out + d])));
            }
          }
      }
    }
    INFO("worst |dvar| / signal_var " << worst_var << ", worst |dmean| / (1 + |mean|) " << worst_mean);
    CHECK(worst_var < 1e-12);
    CHECK(worst_mean < 1e-13);
  }
}

TEST_CASE("every kernel path computes the shared-kernel expectation bit for bit alike", "[lib][gp][shared][kernels]") {
  const int n_in = 21, n_out = 14;
  const hgp::GpSpec spec = shared_spec(n_in, n_out, 120, 37, 11);
  std::vector<double> derived;
  const hgp::GpView view = shared_view(spec, &derived);
  const int points = 2 * n_in + 1;
  hgp::UtWeights ut;
  const std::vector<double> q = sigma_points(spec.inducing.data() + 3 * n_in, n_in, 0.2, &ut);
  std::vector<double> weights(points);
  for (int p = 0; p < points; ++p) weights[p] = p == 0 ? ut.mean_centre : ut.other;
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(n_in, spec.n_inducing, points, n_out));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> first_mean, first_var;
  for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
    INFO("kernel path " << path->path);
    std::vector<double> mean(n_out * points), var(n_out);
    REQUIRE(hgp::gp_predict_expected_on(*path, view, q.data(), points, n_in, weights.data(), true, mean.data(),
                                        var.data(), scratch));
    CHECK(scratch.high_water() <= hgp::gp_predict_scratch_bytes(n_in, spec.n_inducing, points, n_out));
    if (first_mean.empty()) {
      first_mean = mean;
      first_var = var;
    } else {
      CHECK(mean == first_mean);
      CHECK(var == first_var);
    }
  }
}

TEST_CASE("a model with shared kernels loads onto the shared path and rolls out as the per-output path",
          "[lib][gp][shared][rollout]") {
  // One mode of the sliding-mass shape (n_x 2, n_u 1): its dynamics GP has a shared
  // kernel; the same model with one lengthscale moved by an ulp takes the per-output path.
  hgp::ModelSpec model;
  model.n_x = 2;
  model.n_u = 1;
  model.name = "shared kernel";
  model.mode_gp = {shared_spec(3, 2, 50, 12, 5)};
  model.mode_points = {50};
  model.initial_mode_prob = {1.0};
  model.guard.n_in = 3;
  model.guard.n_class = 1;
  model.guard.labels = {0};
  model.guard.n_sv_per_class = {0};
  model.guard.input_mean = {0, 0, 0};
  model.guard.input_std = {1, 1, 1};
  model.guard.gamma = 1;
  hgp::ModelSpec unshared = model;
  unshared.mode_gp[0].lengthscale[4] = std::nextafter(unshared.mode_gp[0].lengthscale[4], 10.0);
  hgp_test::LoadedModel a(model), b(unshared);
  REQUIRE(a.status == HGP_OK);
  REQUIRE(b.status == HGP_OK);
  CHECK(a.model->view.mode_gp[0].shared_variance_form != nullptr);
  CHECK(b.model->view.mode_gp[0].shared_variance_form == nullptr);
  hgp_test::RolloutRunner ra(a.model, hgp_limits{30, 1, 16}), rb(b.model, hgp_limits{30, 1, 16});
  for (hgp_test::RolloutRunner* r : {&ra, &rb}) {
    r->x0_mean = {0.3, -0.1};
    r->x0_cov = {1e-2, 0, 0, 1e-2};
    r->K = {-0.5, -0.2};
    r->k = {0.1};
    r->S = {1e-3};
    r->request.initial_mode = 0;
    REQUIRE(r->run() == HGP_OK);
  }
  for (int t = 0; t <= 30; ++t)
    for (int i = 0; i < 2; ++i) {
      CHECK_THAT(ra.mean(t, 0, i), Catch::Matchers::WithinAbs(rb.mean(t, 0, i), 1e-9));
      for (int j = 0; j < 2; ++j)
        CHECK_THAT(ra.cov(t, 0, i, j), Catch::Matchers::WithinAbs(rb.cov(t, 0, i, j), 1e-9 * (1 + std::fabs(rb.cov(t, 0, i, j)))));
    }
}
