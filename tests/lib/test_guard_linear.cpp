// Tests of the guard linearised at a component's centre (guard_linear.hpp): labels of
// Monte Carlo clouds equal libsvm's svm_predict, centres on decision boundaries and
// clouds straddling them included; small gamma labels most samples linearly, large gamma
// falls back on wide clouds and still agrees; non-finite samples and centres; 3- to
// 5-class guards; the bound holds against the exact path's decision values.
#include <catch2/catch.hpp>

#include <libsvm/svm.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "guard_linear.hpp"
#include "libsvm_cluster_guard.hpp"
#include "libsvm_convert.hpp"
#include "svm_guard.hpp"
#include "test_support.hpp"

namespace {

// An n_class RBF C-SVC trained with libsvm on Gaussian clusters (raw inputs shifted by
// 1.5 i - 4 and scaled by 0.3 + 0.2 i, labels n_class - 1 - c), with the guard arrays,
// transposed SV rows and scratch that the linearised path takes.
struct LinearGuardFixture : hgp_test::LibsvmClusterGuard {
  hgp::SvmSpec spec;
  std::unique_ptr<hgp_test::SvmViewHolder> holder;
  std::vector<double> sv_rows;
  std::unique_ptr<hgp_test::AlignedBuffer> memory;
  std::unique_ptr<hgp::ScratchArena> scratch;

  LinearGuardFixture(int inputs, int classes, double gamma, double C, int n_train, double spread,
                     uint64_t seed)
      : LibsvmClusterGuard({inputs, classes, gamma, C, n_train, spread, seed},
                           hgp_test::arithmetic_sequence(inputs, -4, 1.5),
                           hgp_test::arithmetic_sequence(inputs, 0.3, 0.2), reversed_labels(classes)) {
    spec = hgp::svm_spec_from_libsvm(model, n_in, mean, std_dev);
    holder.reset(new hgp_test::SvmViewHolder(spec));
    sv_rows.resize(size_t(spec.n_sv) * n_in);
    hgp::transpose_support_vectors(view(), sv_rows.data());
    memory.reset(new hgp_test::AlignedBuffer(hgp::guard_linear_scratch_bytes(view())));
    scratch.reset(new hgp::ScratchArena(memory->data, memory->size));
  }
  static std::vector<int> reversed_labels(int classes) {
    std::vector<int> label(static_cast<size_t>(classes));
    for (int c = 0; c < classes; ++c) label[size_t(c)] = classes - 1 - c;
    return label;
  }

  const hgp::SvmView& view() const { return holder->view; }

  // A raw point at standardised coordinates z.
  std::vector<double> raw(const std::vector<double>& z) const {
    std::vector<double> x(n_in);
    for (int i = 0; i < n_in; ++i) x[i] = mean[i] + std_dev[i] * z[i];
    return x;
  }
};

// A point on a decision boundary: the segment between two random points (standardised
// N(0, 1.4^2)) of different libsvm labels bisected to adjacent doubles in t; and the
// segment's unit direction in standardised units (it crosses the boundary there).
struct BoundaryPoint {
  std::vector<double> x, direction;
};
BoundaryPoint boundary_point(const LinearGuardFixture& f, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> a(f.n_in), b(f.n_in), x(f.n_in);
  for (;;) {
    std::vector<double> za(f.n_in), zb(f.n_in);
    for (int i = 0; i < f.n_in; ++i) {
      za[i] = 1.4 * normal(rng);
      zb[i] = 1.4 * normal(rng);
    }
    a = f.raw(za);
    b = f.raw(zb);
    const int la = f.libsvm_label(a.data());
    if (la == f.libsvm_label(b.data())) continue;
    double lo = 0, hi = 1;
    auto at = [&](double t) {
      for (int i = 0; i < f.n_in; ++i) x[i] = a[i] + t * (b[i] - a[i]);
    };
    for (int it = 0; it < 200 && std::nextafter(lo, 1.0) < hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      at(mid);
      (f.libsvm_label(x.data()) == la ? lo : hi) = mid;
    }
    at(lo);
    std::vector<double> direction(f.n_in);
    double length = 0;
    for (int i = 0; i < f.n_in; ++i) {
      direction[i] = zb[i] - za[i];
      length += direction[i] * direction[i];
    }
    for (double& v : direction) v /= std::sqrt(length);
    return BoundaryPoint{x, direction};
  }
}

// n samples (raw, n_in x n) around centre: N(0, diag(spread_i^2)) in standardised units,
// spread_i = spread times a per-input factor in [0.5, 1.5] (a component is not round).
std::vector<double> cloud(const LinearGuardFixture& f, const std::vector<double>& centre, int n,
                          double spread, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> factor(0.5, 1.5);
  std::vector<double> scale(f.n_in), x(size_t(n) * f.n_in);
  for (int i = 0; i < f.n_in; ++i) scale[i] = spread * factor(rng) * f.std_dev[i];
  for (int p = 0; p < n; ++p)
    for (int i = 0; i < f.n_in; ++i) x[size_t(p) * f.n_in + i] = centre[i] + scale[i] * normal(rng);
  return x;
}

struct CloudTally {
  long samples = 0, mismatches = 0, clouds = 0, mixed_clouds = 0;
  hgp::GuardLinearCounts counts;
};

// Classifies one cloud linearised at centre; compares every label with svm_predict.
void check_cloud(const LinearGuardFixture& f, const std::vector<double>& centre,
                 const std::vector<double>& samples, CloudTally& tally) {
  const int n = int(samples.size() / f.n_in);
  std::vector<int32_t> got(n, -1);
  REQUIRE(hgp::guard_classify_linearised(f.view(), f.sv_rows.data(), centre.data(), samples.data(), n,
                                         got.data(), &tally.counts, *f.scratch));
  int first_label = -1;
  bool mixed = false;
  for (int p = 0; p < n; ++p) {
    const int expected = f.libsvm_label(samples.data() + size_t(p) * f.n_in);
    tally.mismatches += got[p] != expected;
    if (first_label < 0) first_label = expected;
    mixed |= expected != first_label;
  }
  tally.samples += n;
  ++tally.clouds;
  tally.mixed_clouds += mixed;
}

// Clouds of 256 samples: n_random around random training points, n_boundary around
// boundary points moved along the crossing segment by 0, 0.5, 1, 2, 4 cloud spreads (the
// first three straddle the boundary); every label must equal svm_predict.
CloudTally check_clouds(const LinearGuardFixture& f, int n_random, int n_boundary, double spread,
                        uint64_t seed) {
  REQUIRE(f.model != nullptr);
  INFO("guard: " << f.n_in << " inputs, " << f.n_class << " classes, " << f.spec.n_sv
                 << " SVs, gamma " << f.param.gamma << ", cloud spread " << spread);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, int(f.nodes.size()) - 1);
  const double offsets[5] = {0, 0.5, 1, 2, 4};
  CloudTally tally;
  long straddling = 0, straddling_mixed = 0;
  for (int c = 0; c < n_random + n_boundary; ++c) {
    std::vector<double> centre;
    const double offset = offsets[c % 5];
    if (c < n_random) {
      const auto& node = f.nodes[pick(rng)];
      std::vector<double> z(f.n_in);
      for (int i = 0; i < f.n_in; ++i) z[i] = node[i].value;
      centre = f.raw(z);
    } else {
      const BoundaryPoint boundary = boundary_point(f, rng);
      centre = boundary.x;
      for (int i = 0; i < f.n_in; ++i) centre[i] += offset * spread * boundary.direction[i] * f.std_dev[i];
    }
    const long mixed_before = tally.mixed_clouds;
    check_cloud(f, centre, cloud(f, centre, 256, spread, rng), tally);
    if (c >= n_random && offset <= 1) {
      ++straddling;
      straddling_mixed += tally.mixed_clouds - mixed_before;
    }
  }
  INFO("samples " << tally.samples << ", linear " << tally.counts.linear << ", exact "
                  << tally.counts.exact << ", whole batches " << tally.counts.whole_batches
                  << ", clouds with two labels " << tally.mixed_clouds);
  CHECK(tally.mismatches == 0);
  CHECK(tally.counts.linear + tally.counts.exact == tally.samples);
  CHECK(straddling_mixed == straddling);  // clouds at and next to a boundary straddle it
  return tally;
}

}  // namespace

TEST_CASE("linearised guard, 21-D 4-class, small gamma: svm_predict's labels, most linear",
          "[lib][guard][linear]") {
  struct Case {
    double gamma, min_linear;  // the fraction labelled linearly must reach min_linear
  };
  long exact = 0;
  for (const Case& c : {Case{1e-5, 0.95}, Case{1e-4, 0.95}, Case{1e-3, 0.6}}) {
    LinearGuardFixture f(21, 4, c.gamma, 512, 400, 0.5, 41);
    const CloudTally tally = check_clouds(f, 20, 20, 0.05, 17);
    INFO("gamma " << c.gamma << ": linear " << tally.counts.linear << " of " << tally.samples);
    // The bound is far from vacuous, boundary clouds included.
    CHECK(tally.counts.linear >= c.min_linear * tally.samples);
    if (c.gamma <= 1e-4) CHECK(tally.counts.whole_batches == 0);
    exact += tally.counts.exact;
  }
  CHECK(exact > 0);  // and samples next to the boundaries were sent to the exact path
}

TEST_CASE("linearised guard, large gamma (sliding-mass shape): svm_predict's labels via the fallback",
          "[lib][guard][linear]") {
  for (double gamma : {0.25, 1.0}) {
    LinearGuardFixture f(3, 6, gamma, 100, 600, 1.2, 31);
    const CloudTally wide = check_clouds(f, 10, 10, 0.5, 5);
    INFO("gamma " << gamma);
    CHECK(wide.counts.whole_batches > 0);  // the probe saw the bound fail and gave up,
    CHECK(wide.counts.screened > 0);       // some before forming the gradients
    // Narrow clouds are still mostly linear at these gammas (the curvature bound, 3 inputs).
    const CloudTally narrow = check_clouds(f, 10, 10, 0.003, 6);
    INFO("gamma " << gamma << ": narrow clouds " << narrow.counts.linear << " of " << narrow.samples << " linear");
    CHECK(narrow.counts.linear >= 0.9 * narrow.samples);
  }
}

TEST_CASE("linearised guard, 3- and 5-class guards: svm_predict's labels", "[lib][guard][linear]") {
  {
    LinearGuardFixture f(6, 3, 1e-3, 200, 300, 0.8, 3);
    const CloudTally tally = check_clouds(f, 10, 10, 0.05, 8);
    CHECK(tally.counts.linear >= 0.9 * tally.samples);
  }
  {
    LinearGuardFixture f(9, 5, 1e-4, 500, 500, 0.9, 4);
    const CloudTally tally = check_clouds(f, 10, 10, 0.05, 9);
    CHECK(tally.counts.linear >= 0.9 * tally.samples);
  }
  {  // moderate gamma: fewer certain, the same labels
    LinearGuardFixture f(9, 5, 0.02, 50, 500, 0.9, 4);
    check_clouds(f, 10, 10, 0.05, 9);
  }
}

TEST_CASE("linearised guard: the bound covers the exact path's decision values",
          "[lib][guard][linear]") {
  struct Shape {
    int n_in, n_class;
    double gamma, C, spread;
  };
  for (const Shape& shape : {Shape{21, 4, 1e-4, 512, 0.3}, Shape{21, 4, 2e-3, 64, 0.3},
                             Shape{3, 6, 0.25, 100, 0.2}, Shape{9, 5, 0.02, 50, 0.5}}) {
    LinearGuardFixture f(shape.n_in, shape.n_class, shape.gamma, shape.C, 400, 0.8, 13);
    const hgp::SvmView& view = f.view();
    const int n_pairs = hgp::svm_pair_count(view), n = 512;
    std::mt19937_64 rng(21);
    std::normal_distribution<double> normal(0, 1);
    double worst_ratio = 0, median_bound_sum = 0;
    long covered = 0, checked = 0;
    for (int c = 0; c < 8; ++c) {
      std::vector<double> z(f.n_in);
      for (double& v : z) v = normal(rng);
      const std::vector<double> centre = f.raw(z);
      // Spreads from tiny (rounding-dominated bound) to wide (Taylor-dominated).
      const double spread = shape.spread * std::pow(10.0, -c % 4);
      const std::vector<double> x = cloud(f, centre, n, spread, rng);
      std::vector<double> lin(size_t(n) * n_pairs), bound(lin.size()), exact(lin.size());
      std::vector<int32_t> labels(n);
      REQUIRE(hgp::guard_linearised_decisions(view, f.sv_rows.data(), centre.data(), x.data(), n,
                                              lin.data(), bound.data(), *f.scratch));
      REQUIRE(hgp::svm_classify_exact(view, f.sv_rows.data(), x.data(), n, labels.data(), exact.data(),
                                      *f.scratch));
      std::vector<double> bounds;
      for (size_t k = 0; k < lin.size(); ++k) {
        ++checked;
        REQUIRE(std::isfinite(bound[k]));
        const double error = std::fabs(lin[k] - exact[k]);
        covered += error <= bound[k];
        worst_ratio = std::fmax(worst_ratio, error / bound[k]);
        bounds.push_back(bound[k]);
      }
      std::nth_element(bounds.begin(), bounds.begin() + bounds.size() / 2, bounds.end());
      median_bound_sum += bounds[bounds.size() / 2];
    }
    INFO("n_in " << shape.n_in << ", gamma " << shape.gamma << ": worst |error| / bound " << worst_ratio
                 << ", mean median bound " << median_bound_sum / 8);
    CHECK(covered == checked);
    // Not vacuous either: the error reaches a visible fraction of the bound somewhere.
    CHECK(worst_ratio > 1e-3);
  }
}

TEST_CASE("linearised guard: non-finite samples and centres, one-class guards, batch sizes",
          "[lib][guard][linear]") {
  LinearGuardFixture f(21, 4, 1e-4, 512, 300, 0.5, 7);
  const hgp::SvmView& view = f.view();
  const int d = f.n_in;
  std::mt19937_64 rng(2);
  const std::vector<double> centre = boundary_point(f, rng).x;
  std::vector<double> x = cloud(f, centre, 100, 0.05, rng);
  x[3] = std::nan("");
  x[size_t(10) * d] = INFINITY;
  x[size_t(20) * d + 1] = -INFINITY;
  x[size_t(30) * d + 2] = 1e200;  // finite, but its distances overflow
  x[size_t(40) * d] = 1e6;        // far away, finite
  auto expect_libsvm = [&](const std::vector<int32_t>& got, int n) {
    int mismatches = 0;
    for (int p = 0; p < n; ++p) mismatches += got[p] != f.libsvm_label(x.data() + size_t(p) * d);
    return mismatches;
  };
  {
    std::vector<int32_t> got(100, -1);
    hgp::GuardLinearCounts counts;
    REQUIRE(hgp::guard_classify_linearised(view, f.sv_rows.data(), centre.data(), x.data(), 100, got.data(),
                                           &counts, *f.scratch));
    CHECK(counts.exact >= 5);  // the five odd samples at least
    CHECK(counts.linear + counts.exact == 100);
    CHECK(expect_libsvm(got, 100) == 0);
    std::vector<double> lin(size_t(100) * hgp::svm_pair_count(view)), bound(lin.size());
    REQUIRE(hgp::guard_linearised_decisions(view, f.sv_rows.data(), centre.data(), x.data(), 100, lin.data(),
                                            bound.data(), *f.scratch));
    for (int p : {0, 10, 20, 30}) CHECK(std::isinf(bound[size_t(p) * hgp::svm_pair_count(view)]));
  }
  // A non-finite centre: the whole batch goes to svm_classify.
  for (double bad : {std::nan(""), double(INFINITY)}) {
    std::vector<double> c = centre;
    c[5] = bad;
    std::vector<int32_t> got(100, -1);
    hgp::GuardLinearCounts counts;
    REQUIRE(hgp::guard_classify_linearised(view, f.sv_rows.data(), c.data(), x.data(), 100, got.data(),
                                           &counts, *f.scratch));
    CHECK(counts.linear == 0);
    CHECK(counts.whole_batches == 1);
    CHECK(counts.screened == 0);
    CHECK(expect_libsvm(got, 100) == 0);
  }
  // Batch sizes around the lane block, the probe and the gather buffer.
  const std::vector<double> y = cloud(f, centre, 300, 0.2, rng);
  for (int n : {1, 7, 8, 9, hgp::kGuardLinearProbe - 1, hgp::kGuardLinearProbe + 1, 65, 300}) {
    std::vector<int32_t> got(n + 1, -7), exact(n);
    REQUIRE(hgp::guard_classify_linearised(view, f.sv_rows.data(), centre.data(), y.data(), n, got.data(),
                                           nullptr, *f.scratch));
    REQUIRE(hgp::svm_classify_exact(view, f.sv_rows.data(), y.data(), n, exact.data(), nullptr, *f.scratch));
    CHECK(std::vector<int32_t>(got.begin(), got.begin() + n) == exact);
    CHECK(got[n] == -7);  // nothing written past the end
  }
  // The size function covers the peak use; scratch too small is false, not a crash.
  {
    const size_t bytes = hgp::guard_linear_scratch_bytes(view);
    hgp_test::AlignedBuffer memory(bytes);
    hgp::ScratchArena arena(memory.data, memory.size);
    std::vector<int32_t> got(300);
    REQUIRE(hgp::guard_classify_linearised(view, f.sv_rows.data(), centre.data(), y.data(), 300, got.data(),
                                           nullptr, arena));
    CHECK(arena.high_water() <= bytes);
    CHECK(arena.used() == 0);
    for (size_t tight : {size_t(0), size_t(640), arena.high_water() - 64}) {
      hgp::ScratchArena small(memory.data, tight);
      CHECK_FALSE(hgp::guard_classify_linearised(view, f.sv_rows.data(), centre.data(), y.data(), 300,
                                                 got.data(), nullptr, small));
    }
  }
  // A one-class guard answers its label.
  hgp::SvmSpec one;
  one.n_in = 2;
  one.n_class = 1;
  one.gamma = 0.5;
  one.input_mean = {0, 0};
  one.input_std = {1, 1};
  one.labels = {3};
  one.n_sv_per_class = {0};
  hgp_test::SvmViewHolder one_holder(one);
  hgp_test::AlignedBuffer one_memory(hgp::guard_linear_scratch_bytes(one_holder.view));
  hgp::ScratchArena one_scratch(one_memory.data, one_memory.size);
  const double points[6] = {0, 1, 2, 3, NAN, 5}, c2[2] = {0, 0};
  int32_t got[3] = {-1, -1, -1};
  REQUIRE(hgp::guard_classify_linearised(one_holder.view, nullptr, c2, points, 3, got, nullptr, one_scratch));
  CHECK((got[0] == 3 && got[1] == 3 && got[2] == 3));
}
