// Tests of the guard: a 5-class RBF C-SVC trained here with libsvm; on 10,000 random
// points the flat implementation gives libsvm's svm_predict labels exactly and its
// svm_predict_values decision values to 1e-12 relative (in fact bit for bit).
#include <catch2/catch.hpp>

#include <libsvm/svm.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "libsvm_convert.hpp"
#include "svm_guard.hpp"
#include "test_support.hpp"

namespace {

void silent(const char*) {}

struct TrainedGuard {
  int n_in = 6, n_class = 5;
  std::vector<double> mean, std_dev;
  std::vector<std::vector<svm_node>> nodes;
  std::vector<svm_node*> rows;
  std::vector<double> labels;
  svm_problem problem{};
  svm_parameter param{};
  svm_model* model = nullptr;

  // Raw data: 5 Gaussian clusters (labels 4, 0, 3, 1, 2 to exercise label order) in a
  // scaled, shifted space, so that standardisation matters.
  explicit TrainedGuard(uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0, 1);
    const int n_train = 600;
    const int class_label[5] = {4, 0, 3, 1, 2};
    std::vector<std::vector<double>> centres(n_class, std::vector<double>(n_in));
    for (auto& c : centres)
      for (double& v : c) v = 1.2 * normal(rng);
    std::vector<std::vector<double>> raw;
    for (int k = 0; k < n_train; ++k) {
      const int c = k % n_class;
      std::vector<double> x(n_in);
      for (int i = 0; i < n_in; ++i) x[i] = (centres[c][i] + normal(rng)) * (1 + i) + 3.0 * i;
      raw.push_back(x);
      labels.push_back(class_label[c]);
    }
    mean.assign(n_in, 0);
    std_dev.assign(n_in, 0);
    for (auto& x : raw)
      for (int i = 0; i < n_in; ++i) mean[i] += x[i] / n_train;
    for (auto& x : raw)
      for (int i = 0; i < n_in; ++i) std_dev[i] += (x[i] - mean[i]) * (x[i] - mean[i]) / (n_train - 1);
    for (double& s : std_dev) s = std::sqrt(s);
    for (auto& x : raw) nodes.push_back(standardised_nodes(x.data()));
    for (auto& n : nodes) rows.push_back(n.data());
    problem.l = n_train;
    problem.y = labels.data();
    problem.x = rows.data();
    param.svm_type = C_SVC;
    param.kernel_type = RBF;
    param.gamma = 0.4;
    param.C = 5;
    param.cache_size = 20;
    param.eps = 1e-3;
    param.shrinking = 1;
    svm_set_print_string_function(&silent);
    REQUIRE(svm_check_parameter(&problem, &param) == nullptr);
    model = svm_train(&problem, &param);
  }
  ~TrainedGuard() { svm_free_and_destroy_model(&model); }

  // The same standardisation expression as the runtime, fed to libsvm densely.
  std::vector<svm_node> standardised_nodes(const double* x) const {
    std::vector<svm_node> n(n_in + 1);
    for (int i = 0; i < n_in; ++i) {
      n[i].index = i + 1;
      n[i].value = (x[i] - mean[i]) / std_dev[i];
    }
    n[n_in].index = -1;
    return n;
  }
};

}  // namespace

TEST_CASE("guard labels and decision values equal libsvm's", "[lib][guard]") {
  TrainedGuard trained(11);
  REQUIRE(trained.model != nullptr);
  REQUIRE(trained.model->nr_class == 5);
  const hgp::SvmSpec spec = hgp::svm_spec_from_libsvm(trained.model, trained.n_in, trained.mean, trained.std_dev);
  hgp_test::SvmViewHolder holder(spec);
  const hgp::SvmView& view = holder.view;
  std::vector<double> sv_rows(size_t(spec.n_sv) * spec.n_in);
  hgp::transpose_support_vectors(view, sv_rows.data());
  hgp_test::AlignedBuffer memory(hgp::svm_scratch_bytes(view));
  hgp::ScratchArena scratch(memory.data, memory.size);

  const int n_points = 10000, n_pairs = hgp::svm_pair_count(view);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> points(size_t(n_points) * spec.n_in);
  for (int p = 0; p < n_points; ++p)
    for (int i = 0; i < spec.n_in; ++i)
      points[size_t(p) * spec.n_in + i] = trained.mean[i] + 1.3 * trained.std_dev[i] * normal(rng);
  std::vector<int32_t> labels(n_points);
  std::vector<double> decisions(size_t(n_points) * n_pairs);
  REQUIRE(hgp::svm_classify(view, sv_rows.data(), points.data(), n_points, labels.data(),
                            decisions.data(), scratch));

  int label_mismatches = 0, value_mismatches = 0, bit_identical = 0;
  std::vector<int> label_histogram(5, 0);
  std::vector<double> expected(n_pairs);
  for (int p = 0; p < n_points; ++p) {
    const std::vector<svm_node> x = trained.standardised_nodes(points.data() + size_t(p) * spec.n_in);
    const int libsvm_label = int(svm_predict(trained.model, x.data()));
    svm_predict_values(trained.model, x.data(), expected.data());
    if (libsvm_label != labels[p]) ++label_mismatches;
    ++label_histogram[libsvm_label];
    for (int q = 0; q < n_pairs; ++q) {
      const double got = decisions[size_t(p) * n_pairs + q];
      if (std::fabs(got - expected[q]) > 1e-12 * std::fabs(expected[q])) ++value_mismatches;
      if (std::memcmp(&got, &expected[q], sizeof(double)) == 0) ++bit_identical;
    }
  }
  CHECK(label_mismatches == 0);
  CHECK(value_mismatches == 0);
  INFO("bit-identical decision values: " << bit_identical << " of " << n_points * n_pairs);
  CHECK(bit_identical == n_points * n_pairs);
  for (int c = 0; c < 5; ++c) CHECK(label_histogram[c] > 100);  // every class is exercised
}

TEST_CASE("a libsvm model rebuilt from a guard's view predicts as the trained one", "[lib][guard]") {
  // hgp-bench guard --model checks a model file's guard against svm_predict through it.
  TrainedGuard trained(12);
  REQUIRE(trained.model != nullptr);
  const hgp::SvmSpec spec = hgp::svm_spec_from_libsvm(trained.model, trained.n_in, trained.mean, trained.std_dev);
  hgp_test::SvmViewHolder holder(spec);
  const hgp::LibsvmModelOfGuard rebuilt(holder.view);
  const int n_pairs = hgp::svm_pair_count(holder.view);
  std::mt19937_64 rng(6);
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> x(trained.n_in), original(n_pairs), again(n_pairs);
  int label_mismatches = 0, value_mismatches = 0;
  std::vector<int> seen(trained.n_class, 0);
  for (int p = 0; p < 2000; ++p) {
    for (int i = 0; i < trained.n_in; ++i) x[i] = trained.mean[i] + 1.3 * trained.std_dev[i] * normal(rng);
    const std::vector<svm_node> nodes = trained.standardised_nodes(x.data());
    const int label = int(svm_predict_values(trained.model, nodes.data(), original.data()));
    label_mismatches += label != int(svm_predict_values(rebuilt.model(), nodes.data(), again.data()));
    value_mismatches += std::memcmp(original.data(), again.data(), sizeof(double) * n_pairs) != 0;
    ++seen[label];
  }
  CHECK(label_mismatches == 0);
  CHECK(value_mismatches == 0);
  for (int c = 0; c < trained.n_class; ++c) CHECK(seen[c] > 50);
}

TEST_CASE("a one-class guard always predicts its label", "[lib][guard]") {
  hgp::SvmSpec spec;
  spec.n_in = 2;
  spec.n_sv = 0;
  spec.n_class = 1;
  spec.input_mean = {0, 0};
  spec.input_std = {1, 1};
  spec.labels = {3};
  spec.n_sv_per_class = {0};
  hgp_test::SvmViewHolder holder(spec);
  hgp_test::AlignedBuffer memory(64 + hgp::svm_scratch_bytes(holder.view));
  hgp::ScratchArena scratch(memory.data, memory.size);
  const double x[4] = {1, 2, 3, 4};
  int32_t labels[2] = {-1, -1};
  REQUIRE(hgp::svm_classify(holder.view, nullptr, x, 2, labels, nullptr, scratch));
  CHECK(labels[0] == 3);
  CHECK(labels[1] == 3);
}

TEST_CASE("the bisector guard separates on the hyperplane between its vectors", "[lib][guard]") {
  const hgp::SvmSpec spec = hgp_test::bisector_guard({-1, 0}, {1, 0}, 0, 1, 0.05);
  hgp_test::SvmViewHolder holder(spec);
  std::vector<double> rows(4);
  hgp::transpose_support_vectors(holder.view, rows.data());
  hgp_test::AlignedBuffer memory(hgp::svm_scratch_bytes(holder.view));
  hgp::ScratchArena scratch(memory.data, memory.size);
  const double x[10] = {-0.01, 5, 0.01, -5, -9, 0, 9, 0, -0.3, 30};
  int32_t labels[5];
  REQUIRE(hgp::svm_classify(holder.view, rows.data(), x, 5, labels, nullptr, scratch));
  CHECK(labels[0] == 0);
  CHECK(labels[1] == 1);
  CHECK(labels[2] == 0);
  CHECK(labels[3] == 1);
  CHECK(labels[4] == 0);
}
