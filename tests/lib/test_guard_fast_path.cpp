// Tests of the guard's fast path (register-tiled exponents -c |s - v|^2 from inner
// products, the guard's own vectorised exp2, per-class decision sums, vectorised votes) and its certified fallback (svm_guard.hpp): on >= 10,000
// points per guard, many of them placed on and within a few ulp of decision boundaries,
// the labels equal libsvm's svm_predict exactly, and the fallback is actually exercised
// there. Guards: 9-D 6-class, and the two served shapes, 3-D 6-class (sliding mass) and
// 21-D 4-class with gamma 2^-9, C 512 (arm).
#include <catch2/catch.hpp>

#include <libsvm/svm.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "libsvm_cluster_guard.hpp"
#include "libsvm_convert.hpp"
#include "svm_guard.hpp"
#include "test_support.hpp"

namespace {

// An n_class RBF C-SVC in n_in dimensions trained with libsvm on overlapping clusters, raw
// inputs shifted by 2 i - 3 and scaled by 0.5 + 0.25 i, labels (5 c + 2) mod n_class.
struct FastGuardFixture : hgp_test::LibsvmClusterGuard {
  FastGuardFixture(int inputs = 9, int classes = 6, double gamma = 0.3, double C = 3, int n_train = 900,
                   double centre_spread = 0.9, uint64_t seed = 23)
      : LibsvmClusterGuard({inputs, classes, gamma, C, n_train, centre_spread, seed},
                           hgp_test::arithmetic_sequence(inputs, -3, 2),
                           hgp_test::arithmetic_sequence(inputs, 0.5, 0.25), labels_of(classes)) {}
  static std::vector<int> labels_of(int classes) {
    std::vector<int> label(static_cast<size_t>(classes));
    for (int c = 0; c < classes; ++c) label[size_t(c)] = (c * 5 + 2) % classes;
    return label;
  }
};

// n_random random points and n_boundaries bisected boundary points (each with its
// neighbours and 1, 2, 4 ulp perturbations): fast labels == svm_predict, the fallback
// taken on the boundary points, hardly ever on random ones; then batches of every size
// around the block edges, fast == exact == svm_classify's default.
void check_fast_guard(const FastGuardFixture& f, int n_random, int n_boundaries, uint64_t seed) {
  REQUIRE(f.model != nullptr);
  REQUIRE(f.model->nr_class == f.n_class);
  const hgp::SvmSpec spec = hgp::svm_spec_from_libsvm(f.model, f.n_in, f.mean, f.std_dev);
  hgp_test::SvmViewHolder holder(spec);
  const hgp::SvmView& view = holder.view;
  std::vector<double> sv_rows(size_t(spec.n_sv) * spec.n_in);
  hgp::transpose_support_vectors(view, sv_rows.data());
  hgp_test::AlignedBuffer memory(hgp::svm_scratch_bytes(view));
  hgp::ScratchArena scratch(memory.data, memory.size);
  const int d = f.n_in;
  INFO("guard: n_in " << d << ", " << f.n_class << " classes, " << spec.n_sv << " SVs");

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  auto random_point = [&](double* x) {
    for (int i = 0; i < d; ++i) x[i] = f.mean[i] + 1.4 * f.std_dev[i] * normal(rng);
  };
  std::vector<double> points;
  points.resize(size_t(n_random) * d);
  for (int p = 0; p < n_random; ++p) random_point(points.data() + size_t(p) * d);
  // Boundary points: bisect the segment between two points of different libsvm labels
  // to adjacent doubles in t, then add the points at t and its neighbours, and tiny
  // per-coordinate perturbations of the boundary point (1, 2, 4 ulp).
  int boundaries = 0;
  std::vector<double> a(d), b(d), x(d);
  while (boundaries < n_boundaries) {
    random_point(a.data());
    random_point(b.data());
    const int la = f.libsvm_label(a.data()), lb = f.libsvm_label(b.data());
    if (la == lb) continue;
    double lo = 0, hi = 1;
    auto at = [&](double t, double* out) {
      for (int i = 0; i < d; ++i) out[i] = a[i] + t * (b[i] - a[i]);
    };
    for (int it = 0; it < 200 && std::nextafter(lo, 1.0) < hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      at(mid, x.data());
      if (f.libsvm_label(x.data()) == la)
        lo = mid;
      else
        hi = mid;
    }
    for (double t : {lo, hi, std::nextafter(lo, -1.0), std::nextafter(hi, 2.0)}) {
      at(t, x.data());
      points.insert(points.end(), x.begin(), x.end());
    }
    at(lo, x.data());
    for (int k : {1, 2, 4}) {
      std::vector<double> y = x;
      for (int i = 0; i < d; ++i) {
        double v = y[i];
        for (int r = 0; r < k; ++r) v = std::nextafter(v, (i + k) % 2 ? 1e300 : -1e300);
        y[i] = v;
      }
      points.insert(points.end(), y.begin(), y.end());
    }
    ++boundaries;
  }
  const int n_points = int(points.size() / d);
  REQUIRE(n_points >= 10000);

  std::vector<int32_t> expected(n_points);
  for (int p = 0; p < n_points; ++p) expected[p] = f.libsvm_label(points.data() + size_t(p) * d);
  // Every instruction-set path this CPU runs: the same labels (their roundings differ,
  // the bound covers each).
  for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
    INFO("kernel path " << path->path);
    std::vector<int32_t> labels(n_points, -1);
    REQUIRE(hgp::svm_classify_fast_on(*path, view, sv_rows.data(), points.data(), n_points,
                                      labels.data(), scratch));
    CHECK(labels == expected);
  }
  std::vector<int32_t> fast(n_points, -1);
  hgp::reset_guard_fast_counts();
  REQUIRE(hgp::svm_classify_fast(view, sv_rows.data(), points.data(), n_points, fast.data(), scratch));
  const hgp::GuardFastCounts counts = hgp::guard_fast_counts();
  CHECK(counts.points == n_points);  // the batch did take the fast path
  int mismatches = 0, boundary_mismatches = 0;
  for (int p = 0; p < n_points; ++p) {
    if (expected[p] != fast[p]) {
      ++mismatches;
      if (p >= n_random) ++boundary_mismatches;
    }
  }
  INFO("points " << n_points << ", fallbacks " << counts.fallbacks);
  CHECK(mismatches == 0);
  CHECK(boundary_mismatches == 0);
  // The boundary points exercise the fallback; random points almost never need it.
  CHECK(counts.fallbacks >= boundaries);
  CHECK(counts.fallbacks < n_points - n_random + n_random / 100);
  // Random points alone: the fallback at most once in 1000.
  hgp::reset_guard_fast_counts();
  REQUIRE(hgp::svm_classify_fast(view, sv_rows.data(), points.data(), n_random, fast.data(), scratch));
  CHECK(hgp::guard_fast_counts().fallbacks <= n_random / 1000);

  // Random points alone, in batches of every size around the block edges.
  for (int batch : {hgp::kGuardFastMin, hgp::kGuardChunk - 1, hgp::kGuardChunk, hgp::kGuardChunk + 1,
                    2 * hgp::kGuardChunk + 7, 256, 333}) {
    std::vector<int32_t> got(batch, -1), exact(batch, -1);
    REQUIRE(hgp::svm_classify_fast(view, sv_rows.data(), points.data(), batch, got.data(), scratch));
    REQUIRE(hgp::svm_classify_exact(view, sv_rows.data(), points.data(), batch, exact.data(), nullptr,
                                    scratch));
    CHECK(got == exact);
    std::vector<int32_t> dispatched(batch, -1);  // whichever path this build's default takes
    REQUIRE(hgp::svm_classify(view, sv_rows.data(), points.data(), batch, dispatched.data(), nullptr,
                              scratch));
    CHECK(dispatched == exact);
  }

  // The boundary points in short blocks, as a rollout's few samples per component come
  // (only the kernel tiles that hold them are computed), on every path.
  const double* boundary = points.data() + size_t(n_random) * d;
  const int n_boundary_points = n_points - n_random;
  for (const hgp::KernelTable* path : hgp_test::kernel_paths())
    for (int batch : {hgp::kGuardFastMin, 5, 7, 8, 9, 12, 16, 17}) {
      INFO("kernel path " << path->path << ", blocks of " << batch);
      int wrong = 0;
      std::vector<int32_t> got(batch, -1);
      for (int first = 0; first + batch <= n_boundary_points; first += batch) {
        REQUIRE(hgp::svm_classify_fast_on(*path, view, sv_rows.data(), boundary + size_t(first) * d, batch,
                                          got.data(), scratch));
        for (int p = 0; p < batch; ++p) wrong += got[size_t(p)] != expected[size_t(n_random + first + p)] ? 1 : 0;
      }
      CHECK(wrong == 0);
    }
}

}  // namespace

TEST_CASE("the guard's vectorised exp2 is within its proven and assumed error", "[lib][guard][fast]") {
  const int n = 1 << 17;
  std::vector<double> y(n), value(n);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(-1075.0, 0.0), small(-1.0, 0.75);
  for (int i = 0; i < n; ++i) {
    if (i < 1024)
      y[i] = -double(i) / 64;
    else if (i < 4096)  // around the reduction's interval edges k + 1/2
      y[i] = 0.5 - double(i - 1024) * 0.5 + 1e-12 * (double(i % 7) - 3);
    else
      y[i] = i % 2 ? uniform(rng) : small(rng);
    if (y[i] > 0.75) y[i] = 0.75;
  }
  for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
  INFO("kernel path " << path->path);
  path->guard_exp2(y.data(), value.data(), n);
  double worst = 0, worst_true = 0;
  for (int i = 0; i < n; ++i) {
    const double e = std::exp2(y[i]);
    const long double t = exp2l(static_cast<long double>(y[i]));
    const double err = std::fabs(value[i] - e);
    const double err_true = double(std::fabs(static_cast<long double>(value[i]) - t));
    if (e > 1e-300) {
      worst = std::fmax(worst, err / e);
      worst_true = std::fmax(worst_true, err_true / double(t));
    }
    CHECK(err <= hgp::kGuardExpRelError * e + 1e-300);
    CHECK(err_true <= 1.8e-14 * double(t) + 4.5e-308);  // the bound proven in guard_fast_kernels.cpp
  }
  INFO("worst relative error vs std::exp2 " << worst << ", vs exp2l " << worst_true);
  CHECK(worst < hgp::kGuardExpRelError);
  CHECK(worst_true < 1.8e-14);
  }
  // Special arguments: 0 and -0 give 1, 0.5 sqrt(2), far below the range a value
  // <= 4.5e-308, NaN NaN.
  const double special[] = {0.0, -0.0, 0.5, -1021.0, -1021.5, -1100, -1e300, -INFINITY, std::nan("")};
  double out[9];
  hgp::svm_guard_exp2(special, out, 9);
  CHECK(out[0] == 1.0);
  CHECK(out[1] == 1.0);
  CHECK(std::fabs(out[2] - std::sqrt(2.0)) <= 2e-14);
  CHECK(std::fabs(out[3] - std::exp2(-1021.0)) <= 1.8e-14 * std::exp2(-1021.0));
  for (int i = 4; i < 8; ++i) CHECK((out[i] >= 0 && out[i] <= 4.5e-308));
  CHECK(std::isnan(out[8]));
  // Any count (the tail is padded): 1..9 arguments.
  for (int count = 1; count <= 9; ++count) {
    std::vector<double> one(count, -1.5), result(count + 1, -7.0);
    hgp::svm_guard_exp2(one.data(), result.data(), count);
    for (int i = 0; i < count; ++i) CHECK(std::fabs(result[i] - std::exp2(-1.5)) <= 1.8e-14 * std::exp2(-1.5));
    CHECK(result[count] == -7.0);  // nothing written past the end
  }
}

TEST_CASE("fast guard path plus fallback gives libsvm's labels, boundaries included",
          "[lib][guard][fast]") {
  FastGuardFixture f;  // 9-D, 6 classes: the generic feature loop
  check_fast_guard(f, 6000, 800, 99);
}

TEST_CASE("fast guard path, 3-D 6-class guard (unrolled feature loop), boundaries included",
          "[lib][guard][fast]") {
  FastGuardFixture f(3, 6, 0.25, 100, 600, 1.2, 31);  // the sliding-mass shape
  check_fast_guard(f, 6000, 800, 7);
}

TEST_CASE("fast guard path, 21-D 4-class guard, gamma 2^-9, C 512, boundaries included",
          "[lib][guard][fast]") {
  FastGuardFixture f(21, 4, 1.0 / 512, 512, 600, 0.6, 41);  // the arm shape
  check_fast_guard(f, 6000, 800, 11);
}

TEST_CASE("non-finite and far-away guard inputs take the exact path in a fast batch",
          "[lib][guard][fast]") {
  for (int n_in : {9, 3}) {
    FastGuardFixture f(n_in, 6, n_in == 3 ? 0.25 : 0.3, 3, 600);
    const hgp::SvmSpec spec = hgp::svm_spec_from_libsvm(f.model, f.n_in, f.mean, f.std_dev);
    hgp_test::SvmViewHolder holder(spec);
    std::vector<double> sv_rows(size_t(spec.n_sv) * spec.n_in);
    hgp::transpose_support_vectors(holder.view, sv_rows.data());
    hgp_test::AlignedBuffer memory(hgp::svm_scratch_bytes(holder.view));
    hgp::ScratchArena scratch(memory.data, memory.size);
    const int n = 64, d = f.n_in;
    std::vector<double> x(size_t(n) * d);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> normal(0, 1);
    for (int p = 0; p < n; ++p)
      for (int i = 0; i < d; ++i) x[size_t(p) * d + i] = f.mean[i] + f.std_dev[i] * normal(rng);
    x[3] = std::nan("");
    x[size_t(10) * d] = INFINITY;
    x[size_t(20) * d + 1] = -INFINITY;
    x[size_t(30) * d + 2] = 1e200;  // finite, but its distances would overflow
    x[size_t(40) * d] = 1e6;        // far away: all kernels underflow, a clean fast point
    std::vector<int32_t> got(n), exact(n);
    hgp::reset_guard_fast_counts();
    REQUIRE(hgp::svm_classify_fast(holder.view, sv_rows.data(), x.data(), n, got.data(), scratch));
    CHECK(hgp::guard_fast_counts().fallbacks >= 4);
    REQUIRE(hgp::svm_classify_exact(holder.view, sv_rows.data(), x.data(), n, exact.data(), nullptr, scratch));
    CHECK(got == exact);
    for (int p = 0; p < n; ++p) {
      std::vector<svm_node> nodes(d + 1);
      for (int i = 0; i < d; ++i) nodes[i] = svm_node{i + 1, (x[size_t(p) * d + i] - f.mean[i]) / f.std_dev[i]};
      nodes[d].index = -1;
      CHECK(got[p] == int(svm_predict(f.model, nodes.data())));
    }
  }
}

// The centre-point GP variance option of the rollout (hgp_rollout_request.variance_at_centre),
// added with the performance work: same means, variance of point 0 equal to the full call's.
#include "gp_predict.hpp"
#include "hgp/hgp.h"
#include "synthetic_model.hpp"

TEST_CASE("gp_predict with one variance point matches the full call at that point",
          "[lib][gp][fast]") {
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 4;
  sizes.n_u = 2;
  sizes.n_inducing = 20;
  std::mt19937_64 rng(8);
  const hgp::GpSpec spec = hgp_test::synthetic_gp(sizes, false, rng);
  const hgp::GpView view = hgp_test::gp_view(spec);
  const int d = sizes.n_x + sizes.n_u, points = 2 * d + 1;
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> q(size_t(d) * points);
  for (double& v : q) v = 0.5 * normal(rng);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(d, spec.n_inducing, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> mean(size_t(sizes.n_x) * points), var(mean.size()), mean1(mean.size()),
      var1(mean.size(), -7.0);
  REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch));
  REQUIRE(hgp::gp_predict(view, q.data(), points, true, mean1.data(), var1.data(), scratch, 1));
  CHECK(mean == mean1);
  for (int o = 0; o < sizes.n_x; ++o) CHECK(var1[o] == var[o]);
  CHECK(var1[sizes.n_x] == -7.0);  // the other points' variances are not touched
}

TEST_CASE("rollouts with the centre-point variance run, are deterministic and validated",
          "[lib][rollout][fast]") {
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 4;
  sizes.n_u = 2;
  sizes.n_modes = 3;
  sizes.n_transitions = 3;
  sizes.n_inducing = 16;
  sizes.n_sv = 30;
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(sizes, 17));
  REQUIRE(loaded.status == HGP_OK);
  hgp_test::RolloutRunner a(loaded.model, hgp_limits{20, 3, 64}), b(loaded.model, hgp_limits{20, 3, 64});
  for (hgp_test::RolloutRunner* r : {&a, &b}) {
    for (int i = 0; i < sizes.n_x; ++i) r->x0_cov[size_t(i) * sizes.n_x + i] = 1e-2;
    for (int i = 0; i < sizes.n_u; ++i) r->S[size_t(i) * sizes.n_u + i] = 1e-3;
    r->request.initial_mode = 0;
    r->request.seed = 5;
  }
  b.request.variance_at_centre = 1;
  REQUIRE(a.run() == HGP_OK);
  REQUIRE(b.run() == HGP_OK);
  const size_t bytes = a.result_bytes();
  std::vector<uint8_t> first(bytes);
  std::memcpy(first.data(), b.result.weight, bytes);
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(first.data(), b.result.weight, bytes) == 0);  // bit-identical rerun
  CHECK(b.result.steps_written == a.result.steps_written);
  // Step 1 has the same mean (the split and GP means do not depend on the option).
  CHECK(b.mean(1, 0, 0) == a.mean(1, 0, 0));
  b.request.variance_at_centre = HGP_PROPAGATE_LINEARISED + 1;  // no such propagation
  CHECK(b.run() == HGP_ERR_BAD_REQUEST);
}
