// libsvm_convert.hpp - an SvmSpec from an in-memory libsvm model (never from a saved
// file: svm_save_model writes support vectors with %.8g), and back: a libsvm model over
// a loaded guard, so that a model file's guard can be checked against svm_predict.
// Tests and hgp-bench use it; the trainer keeps its own.
#pragma once

#include <libsvm/svm.h>

#include <vector>

#include "model_view.hpp"

#include "model_spec.hpp"

namespace hgp {

// model: a trained C-SVC with RBF kernel on inputs standardised by input_mean /
// input_std (n_in each); feature indices 1..n_in (missing nodes are zeros). Labels
// are used as mode indices.
inline SvmSpec svm_spec_from_libsvm(const svm_model* model, int n_in,
                                    const std::vector<double>& input_mean,
                                    const std::vector<double>& input_std) {
  SvmSpec s;
  s.n_in = n_in;
  s.n_sv = model->l;
  s.n_class = model->nr_class;
  s.gamma = model->param.gamma;
  s.input_mean = input_mean;
  s.input_std = input_std;
  for (int c = 0; c < model->nr_class; ++c) {
    s.labels.push_back(model->label[c]);
    s.n_sv_per_class.push_back(model->nSV[c]);
  }
  s.support_vectors.assign(size_t(model->l) * n_in, 0.0);
  for (int sv = 0; sv < model->l; ++sv)
    for (const svm_node* node = model->SV[sv]; node->index != -1; ++node)
      if (node->index >= 1 && node->index <= n_in)
        s.support_vectors[size_t(node->index - 1) * model->l + sv] = node->value;
  const int n_coef = model->nr_class - 1;
  s.sv_coef.assign(size_t(model->l) * n_coef, 0.0);
  for (int k = 0; k < n_coef; ++k)
    for (int sv = 0; sv < model->l; ++sv) s.sv_coef[size_t(k) * model->l + sv] = model->sv_coef[k][sv];
  const int n_pairs = model->nr_class * (model->nr_class - 1) / 2;
  s.rho.assign(model->rho, model->rho + n_pairs);
  return s;
}

// A libsvm C-SVC with the guard's support vectors, coefficients and offsets, for
// svm_predict on standardised inputs ((x - input_mean) / input_std, fed densely as
// features 1..n_in). Owns its arrays; the guard must have n_class >= 2.
class LibsvmModelOfGuard {
 public:
  explicit LibsvmModelOfGuard(const SvmView& svm) {
    const int n_sv = svm.n_sv, n_in = svm.n_in, n_coef = svm.n_class - 1;
    nodes_.assign(size_t(n_sv) * (n_in + 1), svm_node{-1, 0.0});
    for (int sv = 0; sv < n_sv; ++sv) {
      for (int i = 0; i < n_in; ++i)
        nodes_[size_t(sv) * (n_in + 1) + i] = svm_node{i + 1, svm.support_vectors[size_t(i) * n_sv + sv]};
      rows_.push_back(&nodes_[size_t(sv) * (n_in + 1)]);
    }
    coef_.assign(svm.sv_coef, svm.sv_coef + size_t(n_sv) * n_coef);
    for (int k = 0; k < n_coef; ++k) coef_rows_.push_back(coef_.data() + size_t(k) * n_sv);
    rho_.assign(svm.rho, svm.rho + size_t(svm.n_class) * (svm.n_class - 1) / 2);
    label_.assign(svm.labels, svm.labels + svm.n_class);
    n_sv_.assign(svm.n_sv_per_class, svm.n_sv_per_class + svm.n_class);
    model_.param.svm_type = C_SVC;
    model_.param.kernel_type = RBF;
    model_.param.gamma = svm.gamma;
    model_.nr_class = svm.n_class;
    model_.l = n_sv;
    model_.SV = rows_.data();
    model_.sv_coef = coef_rows_.data();
    model_.rho = rho_.data();
    model_.label = label_.data();
    model_.nSV = n_sv_.data();
    model_.free_sv = 0;
  }
  LibsvmModelOfGuard(const LibsvmModelOfGuard&) = delete;
  LibsvmModelOfGuard& operator=(const LibsvmModelOfGuard&) = delete;

  const svm_model* model() const { return &model_; }

 private:
  std::vector<svm_node> nodes_;
  std::vector<svm_node*> rows_;
  std::vector<double> coef_, rho_;
  std::vector<double*> coef_rows_;
  std::vector<int> label_, n_sv_;
  svm_model model_{};
};

}  // namespace hgp
