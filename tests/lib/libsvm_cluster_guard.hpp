// libsvm_cluster_guard.hpp - an n_class RBF C-SVC that libsvm trains on Gaussian clusters, for
// the tests that hold the runtime's guard paths to libsvm's own answers. The training features
// are standardised values; raw inputs are mean + std_dev * feature, so a guard path that
// forgets the standardisation disagrees with libsvm_label.
#pragma once

#include <libsvm/svm.h>

#include <cstdint>
#include <random>
#include <vector>

namespace hgp_test {

struct ClusterGuardShape {
  int n_in = 9, n_class = 6;
  double gamma = 0.3, C = 3;
  int n_train = 900;
  double centre_spread = 0.9;  // standard deviation of the cluster centres (clusters have 1)
  uint64_t seed = 23;
};

// first, first + step, ... (n values): the raw inputs' shifts and scales.
inline std::vector<double> arithmetic_sequence(int n, double first, double step) {
  std::vector<double> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[size_t(i)] = first + step * i;
  return v;
}

class LibsvmClusterGuard {
 public:
  // `mean` and `std_dev` (n_in each) place the raw inputs; sample k belongs to cluster
  // k % n_class and gets the label label_of_cluster[cluster] (not in cluster order, so the
  // guard's label mapping is exercised).
  LibsvmClusterGuard(const ClusterGuardShape& shape, std::vector<double> mean, std::vector<double> std_dev,
                     const std::vector<int>& label_of_cluster)
      : n_in(shape.n_in), n_class(shape.n_class), mean(std::move(mean)), std_dev(std::move(std_dev)) {
    std::mt19937_64 rng(shape.seed);
    std::normal_distribution<double> normal(0, 1);
    std::vector<std::vector<double>> centres(n_class, std::vector<double>(n_in));
    for (auto& c : centres)
      for (double& v : c) v = shape.centre_spread * normal(rng);
    for (int k = 0; k < shape.n_train; ++k) {
      const int c = k % n_class;
      std::vector<svm_node> n(n_in + 1);
      for (int i = 0; i < n_in; ++i) n[i] = svm_node{i + 1, centres[c][i] + normal(rng)};
      n[n_in].index = -1;
      nodes.push_back(n);
      labels.push_back(label_of_cluster[c]);
    }
    for (auto& n : nodes) rows.push_back(n.data());
    problem.l = shape.n_train;
    problem.y = labels.data();
    problem.x = rows.data();
    param.svm_type = C_SVC;
    param.kernel_type = RBF;
    param.gamma = shape.gamma;
    param.C = shape.C;
    param.cache_size = 20;
    param.eps = 1e-3;
    param.shrinking = 1;
    svm_set_print_string_function([](const char*) {});
    model = svm_train(&problem, &param);
  }
  ~LibsvmClusterGuard() { svm_free_and_destroy_model(&model); }
  LibsvmClusterGuard(const LibsvmClusterGuard&) = delete;
  LibsvmClusterGuard& operator=(const LibsvmClusterGuard&) = delete;

  // libsvm's label of a raw point.
  int libsvm_label(const double* raw) const {
    std::vector<svm_node> n(n_in + 1);
    for (int i = 0; i < n_in; ++i) n[i] = svm_node{i + 1, (raw[i] - mean[i]) / std_dev[i]};
    n[n_in].index = -1;
    return int(svm_predict(model, n.data()));
  }

  int n_in, n_class;
  std::vector<double> mean, std_dev, labels;
  std::vector<std::vector<svm_node>> nodes;  // standardised training features
  std::vector<svm_node*> rows;
  svm_problem problem{};
  svm_parameter param{};
  svm_model* model = nullptr;
};

}  // namespace hgp_test
