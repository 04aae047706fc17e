// guard_trainer.hpp - the guard of Algorithm 1, step 5: a multiclass SVM that predicts the next
// mode z_{t+1} from (x_t, u_t). libsvm C-SVC, RBF kernel, on standardised inputs; C and gamma by
// grid search with stratified k-fold cross-validation; exported as the runtime's SvmSpec.
//
// What the runtime must reproduce (and gets from SvmSpec):
//   s_i      = (xu_i - input_mean_i) / input_std_i        (double; a division, not a multiply)
//   K(s, v)  = exp(-gamma * sum_i (s_i - v_i)^2)          (i ascending; every SV is dense)
//   libsvm's one-vs-one vote over the class pairs (i < j) in label order, ties to the lower
//   index, returning labels[argmax]. With n_class == 1 (see below) there are no pairs: the
//   guard always returns labels[0].
//
// Standardisation: population mean and std (divide by n) of each input over all training points.
// An input whose std is at most 1e-10 * max(1, |mean|) is treated as constant and gets std = 1
// (scikit-learn's StandardScaler rule): it is 0 on all training data either way, and a runtime
// value that differs from the constant then enters the kernel in natural units instead of being
// amplified by 1/(tiny std) into a point that is far from every support vector.
//
// Single class: when every training label is the same mode k, no SVM is trained and the spec is
//   n_class = 1, labels = {k}, n_sv_per_class = {0}, n_sv = 0, support_vectors, sv_coef and rho
//   empty, gamma = 1 / n_in (unused; positive so that range checks pass).
// This is also exactly what libsvm's own svm_train produces for one class, and its svm_predict
// then returns label[0]; a runtime that follows libsvm's vote loop handles it with no special case.
//
// Determinism: libsvm's C-SVC training without probability estimates uses no random numbers; the
// search subsample and the fold assignment come from a local SplitMix64 stream seeded by
// options.seed; grid points are evaluated in parallel but each result lands in its own slot and
// the best point is picked afterwards in grid order. Same data + options = same C, gamma, model.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model_spec.hpp"

struct svm_model;  // libsvm's, from <libsvm/svm.h>

namespace hgp {

// Training data of the guard, in raw (unstandardised) units.
struct GuardData {
  int32_t n_in = 0;                 // n_x + n_u
  int32_t n = 0;                    // number of training pairs
  const double* inputs = nullptr;   // (n_in x n) column-major: column t = [x_t; u_t]
  const int32_t* labels = nullptr;  // (n) the next mode z_{t+1} of each pair, >= 0
};

struct GuardTrainOptions {
  // Coarse log2 grids. libsvm's grid.py uses C = 2^-5..2^15 and gamma = 2^3..2^-15 in steps of 2
  // (110 points). On standardised inputs the useful region is smaller: the sliding mass (3
  // inputs) chose C 2^6..2^10, gamma 2^-3..2^-2; the arm (21 inputs) C 2^12, gamma 2^-10..2^-8.
  // The default is 6 x 6 points covering both; the border extension below reaches beyond it.
  std::vector<double> log2_c = {1, 3, 5, 7, 9, 11};
  std::vector<double> log2_gamma = {-11, -9, -7, -5, -3, -1};
  // When the best point lies on the border of the grid and beats every point off that border,
  // the grid grows by one step in that direction (a new row or column of points), at most this
  // many times per direction. Ties (a plateau) do not grow it; a single-valued axis never grows.
  int32_t max_grid_extensions = 3;
  // Last pass: the 3 x 3 neighbourhood at half the grid step around the best point (8 new
  // points). Skipped along an axis whose grid has a single value.
  bool refine = true;
  int32_t folds = 5;                // k of the k-fold CV (clamped to [2, n])
  uint64_t seed = 1;                // subsample and fold assignment
  int32_t threads = 2;              // grid points x folds run on this many std::threads
  // The grid search uses a class-stratified subsample of at most this many points (0 = all);
  // every class keeps at least min(its count, 2 * folds) points. The final model uses all data.
  int32_t max_search_points = 1500;
  // Class weights n / (n_class * n_c) (scikit-learn's "balanced") on C, in CV and the final
  // model; the CV criterion then becomes balanced accuracy (mean per-class recall).
  bool balance_classes = false;
  double eps = 1e-3;                // libsvm's stopping tolerance (its default)
  double cache_mb = 64;             // libsvm's kernel cache per training run
};

// One evaluated grid point.
struct GuardGridPoint {
  double log2_c = 0;
  double log2_gamma = 0;
  double cv_accuracy = 0;           // fraction of search points predicted right when held out
  double cv_balanced_accuracy = 0;  // mean over classes of the per-class recall
  double cpu_seconds = 0;           // CPU time of its k trainings and predictions
};

// What the CLI prints (format_guard_report) and the provenance records.
struct GuardReport {
  int32_t n_train = 0;                  // points of the final model
  int32_t n_in = 0;
  int32_t n_class = 0;
  std::vector<int32_t> class_labels;    // (n_class) ascending
  std::vector<int32_t> class_counts;    // (n_class) training points per class
  int32_t n_constant_inputs = 0;        // inputs that got std = 1 (see the top of this file)
  bool single_class = false;            // no SVM trained; the guard always predicts class_labels[0]
  bool class_weights = false;
  int32_t n_search = 0;                 // points used by the grid search
  int32_t grid_extensions = 0;          // rows/columns added because the best was on the border
  int32_t folds = 0;
  int32_t threads = 0;
  double log2_c = 0, log2_gamma = 0;    // chosen
  double c = 0, gamma = 0;              // chosen, 2^log2_*
  double cv_accuracy = 0;               // at the chosen point
  double cv_balanced_accuracy = 0;
  std::vector<double> cv_recall;        // (n_class) at the chosen point, order of class_labels
  int32_t n_sv = 0;                     // support vectors of the final model
  double train_accuracy = 0;            // final model on its own training data (svm_predict)
  double search_seconds = 0;            // wall time of the grid search
  double search_cpu_seconds = 0;        // its CPU time summed over threads (load-independent)
  double final_seconds = 0;             // final training, conversion and training accuracy
  double total_seconds = 0;
  std::vector<GuardGridPoint> grid;     // every evaluated point: coarse, extensions, refinement
};

// The trained libsvm model with its training nodes, for tests and tools that want libsvm's own
// svm_predict next to the exported spec. Move-only.
class LibsvmGuard {
 public:
  LibsvmGuard();
  ~LibsvmGuard();
  LibsvmGuard(LibsvmGuard&&) noexcept;
  LibsvmGuard& operator=(LibsvmGuard&&) noexcept;

  // svm_predict's label for raw xu (n_in), standardised as described above; the constant label
  // for a single-class guard; -1 when empty.
  int32_t predict(const double* xu) const;
  // libsvm's model (nullptr for a single-class guard or when empty).
  const svm_model* model() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  friend bool train_guard(const GuardData&, const GuardTrainOptions&, SvmSpec*, GuardReport*,
                          std::string*, LibsvmGuard*);
};

// Standardises, grid-searches C and gamma, trains the final model on all data and converts it to
// *spec (support vectors and coefficients copied from memory, never through svm_save_model's %.8g
// text). report and libsvm_out may be null. Returns false with a one-line reason on bad input
// (n or n_in < 1, null arrays, a negative label, non-finite input, empty grids) or a libsvm error.
bool train_guard(const GuardData& data, const GuardTrainOptions& options, SvmSpec* spec,
                 GuardReport* report, std::string* error, LibsvmGuard* libsvm_out = nullptr);

// Per-input population mean and std with the constant-input rule above; returns the number of
// inputs treated as constant.
int32_t guard_standardisation(const GuardData& data, std::vector<double>* mean,
                              std::vector<double>* std_dev);

// Copies an in-memory libsvm C-SVC model (dense SVs with indices 1..n_in) into *spec together with
// the standardisation. False with a reason if the model is not C-SVC/RBF or an SV has an index
// outside 1..n_in.
bool svm_model_to_spec(const svm_model& model, int32_t n_in, const std::vector<double>& mean,
                       const std::vector<double>& std_dev, SvmSpec* spec, std::string* error);

// A few lines for the CLI: data, grid, chosen C and gamma, CV accuracy, SVs, times.
std::string format_guard_report(const GuardReport& report);

}  // namespace hgp
