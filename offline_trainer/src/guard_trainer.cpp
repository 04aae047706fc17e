// guard_trainer.cpp - libsvm guard: standardisation, dense problems, seeded stratified k-fold grid
// search on std::threads, final training and the in-memory svm_model -> SvmSpec conversion.
#include "guard_trainer.hpp"

#include <libsvm/svm.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "elapsed_time.hpp"
#include "hgp/clock.hpp"
#include "parallel_for.hpp"
#include "seed_mix.hpp"

namespace hgp {
namespace {

using Clock = std::chrono::steady_clock;

void libsvm_print_nothing(const char*) {}

// A local, explicitly seeded stream (no rand(), no global state, same on every platform).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() { return splitmix64(&state_); }
  // Uniform in [0, n); the modulo bias is below n / 2^64.
  uint64_t below(uint64_t n) { return next() % n; }

 private:
  uint64_t state_;
};

template <class T>
void seeded_shuffle(std::vector<T>* v, SplitMix64* rng) {
  for (size_t i = v->size(); i > 1; --i) std::swap((*v)[i - 1], (*v)[rng->below(i)]);
}

// Standardised inputs as dense libsvm nodes: row t holds n_in nodes with indices 1..n_in (zeros
// included, so the runtime's dense kernel sums the same terms in the same order) and a -1 node.
struct DenseProblem {
  int32_t n_in = 0;
  std::vector<svm_node> nodes;       // (n x (n_in + 1))
  std::vector<double> y;             // (n) labels as libsvm wants them
  const svm_node* row(int32_t t) const { return &nodes[size_t(t) * (n_in + 1)]; }
  svm_node* row(int32_t t) { return &nodes[size_t(t) * (n_in + 1)]; }
};

void standardise_into(const double* xu, int32_t n_in, const std::vector<double>& mean,
                      const std::vector<double>& std_dev, svm_node* out) {
  for (int32_t i = 0; i < n_in; ++i) {
    out[i].index = i + 1;
    out[i].value = (xu[i] - mean[i]) / std_dev[i];
  }
  out[n_in].index = -1;
  out[n_in].value = 0;
}

DenseProblem make_dense_problem(const GuardData& data, const std::vector<double>& mean,
                                const std::vector<double>& std_dev) {
  DenseProblem p;
  p.n_in = data.n_in;
  p.nodes.resize(size_t(data.n) * (data.n_in + 1));
  p.y.resize(data.n);
  for (int32_t t = 0; t < data.n; ++t) {
    standardise_into(data.inputs + size_t(t) * data.n_in, data.n_in, mean, std_dev, p.row(t));
    p.y[t] = double(data.labels[t]);
  }
  return p;
}

svm_parameter make_parameter(double c, double gamma, const GuardTrainOptions& options,
                             std::vector<int>* weight_label, std::vector<double>* weight) {
  svm_parameter param{};
  param.svm_type = C_SVC;
  param.kernel_type = RBF;
  param.degree = 3;
  param.gamma = gamma;
  param.coef0 = 0;
  param.cache_size = options.cache_mb;
  param.eps = options.eps;
  param.C = c;
  param.nr_weight = int(weight_label->size());
  param.weight_label = weight_label->empty() ? nullptr : weight_label->data();
  param.weight = weight->empty() ? nullptr : weight->data();
  param.nu = 0.5;
  param.p = 0.1;
  param.shrinking = 1;
  param.probability = 0;
  return param;
}

// svm_model that frees itself.
struct ModelDeleter {
  void operator()(svm_model* m) const { svm_free_and_destroy_model(&m); }
};
using ModelPtr = std::unique_ptr<svm_model, ModelDeleter>;

// Trains on the rows `members` of `problem` (pointers only; the nodes are shared read-only,
// libsvm never writes to them).
ModelPtr train_on(const DenseProblem& problem, const std::vector<int32_t>& members,
                  const svm_parameter& param) {
  std::vector<svm_node*> x(members.size());
  std::vector<double> y(members.size());
  for (size_t k = 0; k < members.size(); ++k) {
    x[k] = const_cast<svm_node*>(problem.row(members[k]));
    y[k] = problem.y[members[k]];
  }
  svm_problem prob{int(members.size()), y.data(), x.data()};
  // The returned model points into problem.nodes (free_sv = 0), not into x or y.
  return ModelPtr(svm_train(&prob, &param));
}

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string format_log2(double log2_v) {
  return "2^" + format_number(log2_v) + " = " + format_number(std::exp2(log2_v));
}

}  // namespace

// ---- LibsvmGuard ------------------------------------------------------------------------------

struct LibsvmGuard::Impl {
  DenseProblem problem;  // the final model's SVs point into problem.nodes
  ModelPtr model;
  std::vector<double> mean, std_dev;
  int32_t constant_label = -1;  // single-class guard
};

LibsvmGuard::LibsvmGuard() = default;
LibsvmGuard::~LibsvmGuard() = default;
LibsvmGuard::LibsvmGuard(LibsvmGuard&&) noexcept = default;
LibsvmGuard& LibsvmGuard::operator=(LibsvmGuard&&) noexcept = default;

int32_t LibsvmGuard::predict(const double* xu) const {
  if (!impl_) return -1;
  if (!impl_->model) return impl_->constant_label;
  const int32_t n_in = impl_->problem.n_in;
  std::vector<svm_node> nodes(n_in + 1);
  standardise_into(xu, n_in, impl_->mean, impl_->std_dev, nodes.data());
  return int32_t(svm_predict(impl_->model.get(), nodes.data()));
}

const svm_model* LibsvmGuard::model() const { return impl_ ? impl_->model.get() : nullptr; }

// ---- Pieces -----------------------------------------------------------------------------------

int32_t guard_standardisation(const GuardData& data, std::vector<double>* mean,
                              std::vector<double>* std_dev) {
  const int32_t n_in = data.n_in, n = data.n;
  mean->assign(n_in, 0.0);
  std_dev->assign(n_in, 1.0);
  int32_t n_constant = 0;
  for (int32_t i = 0; i < n_in; ++i) {
    double sum = 0;
    for (int32_t t = 0; t < n; ++t) sum += data.inputs[size_t(t) * n_in + i];
    const double m = sum / n;
    double ss = 0;  // two-pass: no cancellation for inputs far from 0
    for (int32_t t = 0; t < n; ++t) {
      const double d = data.inputs[size_t(t) * n_in + i] - m;
      ss += d * d;
    }
    const double s = std::sqrt(ss / n);
    (*mean)[i] = m;
    if (s <= 1e-10 * std::max(1.0, std::fabs(m))) {
      (*std_dev)[i] = 1.0;
      ++n_constant;
    } else {
      (*std_dev)[i] = s;
    }
  }
  return n_constant;
}

bool svm_model_to_spec(const svm_model& model, int32_t n_in, const std::vector<double>& mean,
                       const std::vector<double>& std_dev, SvmSpec* spec, std::string* error) {
  if (model.param.svm_type != C_SVC || model.param.kernel_type != RBF) {
    *error = "guard: libsvm model is not a C-SVC with RBF kernel";
    return false;
  }
  const int32_t k = model.nr_class, l = model.l;
  if (k < 1 || l < 0 || (k > 1 && l < 1)) {
    *error = "guard: libsvm model has " + std::to_string(k) + " classes and " +
             std::to_string(l) + " support vectors";
    return false;
  }
  SvmSpec s;
  s.n_in = n_in;
  s.n_sv = l;
  s.n_class = k;
  s.gamma = model.param.gamma;
  s.input_mean = mean;
  s.input_std = std_dev;
  s.labels.assign(model.label, model.label + k);
  s.n_sv_per_class.assign(model.nSV, model.nSV + k);
  int64_t total = 0;
  for (int32_t c : s.n_sv_per_class) total += c;
  if (total != l) {
    *error = "guard: libsvm nSV sums to " + std::to_string(total) + ", not l = " +
             std::to_string(l);
    return false;
  }
  // (n_sv x n_in) column-major: element (s, i) at [s + i * n_sv].
  s.support_vectors.assign(size_t(l) * n_in, 0.0);
  for (int32_t sv = 0; sv < l; ++sv) {
    for (const svm_node* p = model.SV[sv]; p->index != -1; ++p) {
      if (p->index < 1 || p->index > n_in) {
        *error = "guard: support vector " + std::to_string(sv) + " has feature index " +
                 std::to_string(p->index) + " outside 1.." + std::to_string(n_in);
        return false;
      }
      s.support_vectors[size_t(sv) + size_t(p->index - 1) * l] = p->value;
    }
  }
  // (n_sv x (n_class - 1)) column-major: libsvm's sv_coef[j][s] at [s + j * n_sv].
  s.sv_coef.assign(size_t(l) * (k - 1), 0.0);
  for (int32_t j = 0; j + 1 < k; ++j)
    for (int32_t sv = 0; sv < l; ++sv) s.sv_coef[size_t(sv) + size_t(j) * l] = model.sv_coef[j][sv];
  s.rho.assign(model.rho, model.rho + size_t(k) * (k - 1) / 2);
  *spec = std::move(s);
  return true;
}

// ---- Training: one function per step ---------------------------------------------------------

namespace {

bool check_guard_inputs(const GuardData& data, const GuardTrainOptions& options, std::string* error) {
  if (data.n_in < 1 || data.n < 1 || !data.inputs || !data.labels) {
    *error = "guard: need at least one point with at least one input (n = " +
             std::to_string(data.n) + ", n_in = " + std::to_string(data.n_in) + ")";
    return false;
  }
  if (options.log2_c.empty() || options.log2_gamma.empty()) {
    *error = "guard: empty C or gamma grid";
    return false;
  }
  for (size_t t = 0; t < size_t(data.n); ++t) {
    if (data.labels[t] < 0) {
      *error = "guard: point " + std::to_string(t) + " has negative label " +
               std::to_string(data.labels[t]);
      return false;
    }
    for (int32_t i = 0; i < data.n_in; ++i)
      if (!std::isfinite(data.inputs[t * data.n_in + i])) {
        *error = "guard: point " + std::to_string(t) + " input " + std::to_string(i) +
                 " is not finite";
        return false;
      }
  }
  return true;
}

// The classes in ascending label order (into the report) and their members' row indices.
std::vector<std::vector<int32_t>> group_by_class(const GuardData& data, GuardReport* report) {
  std::map<int32_t, std::vector<int32_t>> members_by_label;
  for (int32_t t = 0; t < data.n; ++t) members_by_label[data.labels[t]].push_back(t);
  std::vector<std::vector<int32_t>> class_members;
  for (auto& [label, members] : members_by_label) {
    report->class_labels.push_back(label);
    report->class_counts.push_back(int32_t(members.size()));
    class_members.push_back(members);
  }
  report->n_class = int32_t(class_members.size());
  return class_members;
}

// One class: no SVM; the guard always answers its label.
SvmSpec single_class_spec(const GuardData& data, const std::vector<double>& mean,
                          const std::vector<double>& std_dev, int32_t label) {
  SvmSpec s;
  s.n_in = data.n_in;
  s.n_sv = 0;
  s.n_class = 1;
  s.gamma = 1.0 / data.n_in;
  s.input_mean = mean;
  s.input_std = std_dev;
  s.labels = {label};
  s.n_sv_per_class = {0};
  return s;
}

// libsvm's per-label weights (nr_weight entries).
struct ClassWeights {
  std::vector<int> label;
  std::vector<double> weight;
};

// From the full data, so cross-validation and the final model weigh the classes alike; empty
// without balance_classes.
ClassWeights balanced_class_weights(const GuardReport& report, int32_t n, bool balance) {
  ClassWeights w;
  if (!balance) return w;
  for (int32_t c = 0; c < report.n_class; ++c) {
    w.label.push_back(report.class_labels[c]);
    w.weight.push_back(double(n) / (double(report.n_class) * report.class_counts[c]));
  }
  return w;
}

// The points the grid search cross-validates on, in ascending row order, with their class.
struct SearchSet {
  std::vector<int32_t> rows;         // indices into the problem
  std::vector<int32_t> classes;      // class index (into class_labels) of each
  std::vector<int32_t> class_count;  // (n_class)
};

// All points, or a stratified subsample of about max_search_points (rare classes keep up to
// 2 * folds points each).
SearchSet stratified_search_set(std::vector<std::vector<int32_t>> members, int32_t n,
                                const GuardTrainOptions& options, int32_t requested_folds,
                                SplitMix64* rng) {
  const int32_t n_class = int32_t(members.size());
  if (options.max_search_points > 0 && n > options.max_search_points) {
    const double fraction = double(options.max_search_points) / n;
    for (std::vector<int32_t>& m : members) {
      const int32_t keep = std::min<int32_t>(
          int32_t(m.size()),
          std::max<int32_t>(2 * requested_folds, int32_t(std::lround(m.size() * fraction))));
      seeded_shuffle(&m, rng);
      m.resize(keep);
      std::sort(m.begin(), m.end());
    }
  }
  std::vector<std::pair<int32_t, int32_t>> rows;
  for (int32_t c = 0; c < n_class; ++c)
    for (int32_t r : members[c]) rows.emplace_back(r, c);
  std::sort(rows.begin(), rows.end());
  SearchSet set;
  set.class_count.assign(n_class, 0);
  for (auto& [r, c] : rows) {
    set.rows.push_back(r);
    set.classes.push_back(c);
    ++set.class_count[c];
  }
  return set;
}

// k folds over the search set (positions into it) and the class weights of each fold's
// training part.
struct Folds {
  int32_t count = 0;
  std::vector<std::vector<int32_t>> train, test;
  std::vector<ClassWeights> weights;
};

// Stratified: each class's points in seeded random order, dealt round-robin, the count
// continuing across classes so the folds differ in size by at most one. A fold's weights keep
// only the classes its training part has: libsvm warns on stderr (not through the print
// function) about a weighted label that is absent.
Folds stratified_folds(const SearchSet& search, int32_t n_class, int32_t requested,
                       const ClassWeights& weights, bool balance, SplitMix64* rng) {
  const int32_t n_search = int32_t(search.rows.size());
  Folds folds;
  folds.count = std::min(requested, n_search);
  std::vector<int32_t> fold_of(n_search);
  std::vector<std::vector<int32_t>> positions(n_class);
  for (int32_t k = 0; k < n_search; ++k) positions[search.classes[k]].push_back(k);
  int32_t dealt = 0;
  for (int32_t c = 0; c < n_class; ++c) {
    seeded_shuffle(&positions[c], rng);
    for (int32_t k : positions[c]) fold_of[k] = dealt++ % folds.count;
  }
  folds.train.resize(folds.count);
  folds.test.resize(folds.count);
  folds.weights.resize(folds.count);
  for (int32_t f = 0; f < folds.count; ++f)
    for (int32_t k = 0; k < n_search; ++k)
      (fold_of[k] == f ? folds.test[f] : folds.train[f]).push_back(k);
  for (int32_t f = 0; f < folds.count && balance; ++f) {
    std::vector<bool> present(n_class, false);
    for (int32_t k : folds.train[f]) present[search.classes[k]] = true;
    for (int32_t c = 0; c < n_class; ++c)
      if (present[c]) {
        folds.weights[f].label.push_back(weights.label[c]);
        folds.weights[f].weight.push_back(weights.weight[c]);
      }
  }
  return folds;
}

// libsvm's own parameter check, once, on the first grid point.
bool libsvm_accepts(const DenseProblem& problem, const GuardTrainOptions& options, ClassWeights weights,
                    std::string* error) {
  svm_parameter param = make_parameter(std::exp2(options.log2_c[0]), std::exp2(options.log2_gamma[0]),
                                       options, &weights.label, &weights.weight);
  std::vector<svm_node*> x{const_cast<svm_node*>(problem.row(0))};
  std::vector<double> y{problem.y[0]};
  svm_problem prob{1, y.data(), x.data()};
  if (const char* message = svm_check_parameter(&prob, &param)) {
    *error = std::string("guard: libsvm rejects the parameters: ") + message;
    return false;
  }
  return true;
}

using GridCoordinates = std::pair<double, double>;  // (log2 C, log2 gamma)

// k-fold cross-validation of grid points, every (point, fold) a task on `threads` threads.
class CrossValidation {
 public:
  CrossValidation(const DenseProblem& problem, const SearchSet& search, Folds& folds,
                  const GuardTrainOptions& options, int32_t n_class, int32_t threads)
      : problem_(problem), search_(search), folds_(folds), options_(options), n_class_(n_class),
        threads_(threads) {}

  // The points' scores, and correct[point * folds + fold][class]: held-out points of that
  // class predicted right.
  std::vector<GuardGridPoint> evaluate(const std::vector<GridCoordinates>& points,
                                       std::vector<std::vector<int32_t>>* correct) const {
    const int32_t k = folds_.count;
    const size_t n_tasks = points.size() * size_t(k);
    correct->assign(n_tasks, std::vector<int32_t>(n_class_, 0));
    std::vector<double> cpu(n_tasks, 0.0);
    std::vector<std::vector<int32_t>> train_rows_of_thread(static_cast<size_t>(threads_));
    parallel_for(n_tasks, threads_, [&](size_t task, int thread) {
      std::vector<int32_t>& train_rows = train_rows_of_thread[size_t(thread)];
      const auto [log2_c, log2_gamma] = points[task / k];
      const int32_t f = int32_t(task % k);
      const double cpu_start = thread_cpu_seconds();
      svm_parameter param = make_parameter(std::exp2(log2_c), std::exp2(log2_gamma), options_,
                                           &folds_.weights[f].label, &folds_.weights[f].weight);
      train_rows.clear();
      for (int32_t p : folds_.train[f]) train_rows.push_back(search_.rows[p]);
      ModelPtr model = train_on(problem_, train_rows, param);
      for (int32_t p : folds_.test[f]) {
        const int32_t row = search_.rows[p];
        if (svm_predict(model.get(), problem_.row(row)) == problem_.y[row])
          ++(*correct)[task][search_.classes[p]];
      }
      cpu[task] = thread_cpu_seconds() - cpu_start;
    });

    const double n_search = double(search_.rows.size());
    std::vector<GuardGridPoint> result;
    for (size_t g = 0; g < points.size(); ++g) {
      std::vector<int32_t> per_class(n_class_, 0);
      GuardGridPoint p;
      for (int32_t f = 0; f < k; ++f) {
        for (int32_t c = 0; c < n_class_; ++c) per_class[c] += (*correct)[g * k + f][c];
        p.cpu_seconds += cpu[g * k + f];
      }
      p.log2_c = points[g].first;
      p.log2_gamma = points[g].second;
      int32_t total = 0;
      double recall_sum = 0;
      for (int32_t c = 0; c < n_class_; ++c) {
        total += per_class[c];
        recall_sum += double(per_class[c]) / search_.class_count[c];
      }
      p.cv_accuracy = double(total) / n_search;
      p.cv_balanced_accuracy = recall_sum / n_class_;
      result.push_back(p);
    }
    return result;
  }

 private:
  const DenseProblem& problem_;
  const SearchSet& search_;
  Folds& folds_;  // make_parameter keeps pointers to a fold's weight arrays
  const GuardTrainOptions& options_;
  int32_t n_class_, threads_;
};

// The grid search's record: every point evaluated, in the order evaluated.
class GridSearch {
 public:
  GridSearch(const CrossValidation& cv, const GuardTrainOptions& options) : cv_(cv), options_(options) {}

  // Evaluates the candidates not evaluated yet (in the given order) and appends them.
  void add(const std::vector<GridCoordinates>& candidates) {
    std::vector<GridCoordinates> fresh;
    for (const auto& p : candidates)
      if (std::find(coordinates_.begin(), coordinates_.end(), p) == coordinates_.end() &&
          std::find(fresh.begin(), fresh.end(), p) == fresh.end())
        fresh.push_back(p);
    if (fresh.empty()) return;
    std::vector<std::vector<int32_t>> correct;
    const std::vector<GuardGridPoint> points = cv_.evaluate(fresh, &correct);
    grid_.insert(grid_.end(), points.begin(), points.end());
    correct_.insert(correct_.end(), correct.begin(), correct.end());
    coordinates_.insert(coordinates_.end(), fresh.begin(), fresh.end());
  }

  double criterion(const GuardGridPoint& p) const {
    return options_.balance_classes ? p.cv_balanced_accuracy : p.cv_accuracy;
  }
  // Best = highest criterion; ties to the smaller C, then the smaller gamma (the smoother model).
  bool better(const GuardGridPoint& a, const GuardGridPoint& b) const {
    if (criterion(a) != criterion(b)) return criterion(a) > criterion(b);
    if (a.log2_c != b.log2_c) return a.log2_c < b.log2_c;
    return a.log2_gamma < b.log2_gamma;
  }
  size_t best_index() const {
    size_t best = 0;
    for (size_t g = 1; g < grid_.size(); ++g)
      if (better(grid_[g], grid_[best])) best = g;
    return best;
  }
  // No point off the border line `border` (of C, or of gamma) scores as well as b.
  bool beats_interior(const GuardGridPoint& b, bool along_c, double border) const {
    for (const GuardGridPoint& p : grid_)
      if ((along_c ? p.log2_c : p.log2_gamma) != border && criterion(p) >= criterion(b)) return false;
    return true;
  }
  const std::vector<GuardGridPoint>& grid() const { return grid_; }
  const std::vector<std::vector<int32_t>>& correct() const { return correct_; }

 private:
  const CrossValidation& cv_;
  const GuardTrainOptions& options_;
  std::vector<GuardGridPoint> grid_;
  std::vector<std::vector<int32_t>> correct_;  // (grid.size() * folds) x n_class
  std::vector<GridCoordinates> coordinates_;
};

double grid_step(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double step = 0;
  for (size_t i = 1; i < v.size(); ++i)
    if (v[i] > v[i - 1] && (step == 0 || v[i] - v[i - 1] < step)) step = v[i] - v[i - 1];
  return step;
}

std::vector<double> sorted_unique(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::vector<GridCoordinates> cross(const std::vector<double>& c_values, const std::vector<double>& g_values) {
  std::vector<GridCoordinates> points;
  for (double lc : c_values)
    for (double lg : g_values) points.emplace_back(lc, lg);
  return points;
}

// The options' grid; then, while the best is on the grid's border and strictly better than
// everything off that border, one more row or column in that direction (the optimum may lie
// outside; at most max_grid_extensions per direction; a plateau of ties does not grow it);
// then, with refine, the 3 x 3 points at half the step around the best. Returns the extensions.
int32_t search_grid(GridSearch* search, const GuardTrainOptions& options) {
  std::vector<double> cs = sorted_unique(options.log2_c), gs = sorted_unique(options.log2_gamma);
  search->add(cross(cs, gs));
  const double step_c = grid_step(cs) > 0 ? grid_step(cs) : 2.0;
  const double step_g = grid_step(gs) > 0 ? grid_step(gs) : 2.0;
  int32_t grown[4] = {0, 0, 0, 0};  // C down, C up, gamma down, gamma up
  for (;;) {
    const GuardGridPoint b = search->grid()[search->best_index()];
    std::vector<GridCoordinates> border;
    auto grow = [&](bool along_c, int direction) {  // direction 0 down, 1 up
      std::vector<double>& values = along_c ? cs : gs;
      int32_t& count = grown[(along_c ? 0 : 2) + direction];
      const double border_value = direction ? values.back() : values.front();
      if (values.size() < 2 || (along_c ? b.log2_c : b.log2_gamma) != border_value ||
          count >= options.max_grid_extensions || !search->beats_interior(b, along_c, border_value))
        return;
      ++count;
      const double step = along_c ? step_c : step_g;
      if (direction) values.push_back(values.back() + step);
      else values.insert(values.begin(), values.front() - step);
      const std::vector<double> added = {direction ? values.back() : values.front()};
      for (const auto& p : along_c ? cross(added, gs) : cross(cs, added)) border.push_back(p);
    };
    grow(true, 0);
    grow(true, 1);
    grow(false, 0);
    grow(false, 1);
    if (border.empty()) break;
    search->add(border);
  }
  if (options.refine) {
    const double hc = grid_step(cs) / 2, hg = grid_step(gs) / 2;
    const GuardGridPoint centre = search->grid()[search->best_index()];
    std::vector<GridCoordinates> fine;
    for (int dc = -1; dc <= 1; ++dc)
      for (int dg = -1; dg <= 1; ++dg) fine.emplace_back(centre.log2_c + dc * hc, centre.log2_gamma + dg * hg);
    search->add(fine);
  }
  return grown[0] + grown[1] + grown[2] + grown[3];
}

// The chosen point's scores into the report.
void report_choice(const GridSearch& search, const SearchSet& set, int32_t folds, GuardReport* report) {
  const std::vector<GuardGridPoint>& grid = search.grid();
  const size_t best = search.best_index();
  report->log2_c = grid[best].log2_c;
  report->log2_gamma = grid[best].log2_gamma;
  report->c = std::exp2(report->log2_c);
  report->gamma = std::exp2(report->log2_gamma);
  report->cv_accuracy = grid[best].cv_accuracy;
  report->cv_balanced_accuracy = grid[best].cv_balanced_accuracy;
  report->cv_recall.assign(report->n_class, 0.0);
  for (int32_t f = 0; f < folds; ++f)
    for (int32_t c = 0; c < report->n_class; ++c)
      report->cv_recall[c] += double(search.correct()[best * folds + f][c]) / set.class_count[c];
  report->grid = grid;
  for (const GuardGridPoint& p : grid) report->search_cpu_seconds += p.cpu_seconds;
}

// The final model on all data at the chosen (C, gamma), and its training accuracy.
bool train_final_model(const GuardData& data, const GuardTrainOptions& options, ClassWeights weights,
                       LibsvmGuard::Impl* impl, GuardReport* report, std::string* error) {
  svm_parameter param = make_parameter(report->c, report->gamma, options, &weights.label, &weights.weight);
  std::vector<int32_t> all_rows(data.n);
  for (int32_t t = 0; t < data.n; ++t) all_rows[t] = t;
  impl->model = train_on(impl->problem, all_rows, param);
  if (!impl->model) {
    *error = "guard: libsvm returned no model";
    return false;
  }
  // The model keeps a shallow copy of param (libsvm never frees its weight arrays); they are
  // locals here, so drop the pointers before the model outlives them.
  impl->model->param.nr_weight = 0;
  impl->model->param.weight_label = nullptr;
  impl->model->param.weight = nullptr;
  int32_t train_correct = 0;
  for (int32_t t = 0; t < data.n; ++t)
    if (svm_predict(impl->model.get(), impl->problem.row(t)) == impl->problem.y[t]) ++train_correct;
  report->train_accuracy = double(train_correct) / data.n;
  return true;
}

}  // namespace

bool train_guard(const GuardData& data, const GuardTrainOptions& options, SvmSpec* spec,
                 GuardReport* report_out, std::string* error, LibsvmGuard* libsvm_out) {
  std::string local_error;
  if (!error) error = &local_error;
  const Clock::time_point start = Clock::now();
  if (!spec) {
    *error = "guard: no output spec";
    return false;
  }
  if (!check_guard_inputs(data, options, error)) return false;
  svm_set_print_string_function(&libsvm_print_nothing);

  GuardReport report;
  report.n_train = data.n;
  report.n_in = data.n_in;
  report.class_weights = options.balance_classes;
  const std::vector<std::vector<int32_t>> class_members = group_by_class(data, &report);
  auto impl = std::make_unique<LibsvmGuard::Impl>();
  report.n_constant_inputs = guard_standardisation(data, &impl->mean, &impl->std_dev);

  if (report.n_class == 1) {
    *spec = single_class_spec(data, impl->mean, impl->std_dev, report.class_labels[0]);
    report.single_class = true;
    report.cv_accuracy = report.cv_balanced_accuracy = report.train_accuracy = 1.0;
    report.cv_recall = {1.0};
    report.total_seconds = seconds_since(start);
    impl->constant_label = report.class_labels[0];
    if (libsvm_out) libsvm_out->impl_ = std::move(impl);
    if (report_out) *report_out = std::move(report);
    return true;
  }

  impl->problem = make_dense_problem(data, impl->mean, impl->std_dev);
  SplitMix64 rng(options.seed);
  const ClassWeights weights = balanced_class_weights(report, data.n, options.balance_classes);
  const int32_t requested_folds = std::max(2, options.folds);
  const SearchSet search_set = stratified_search_set(class_members, data.n, options, requested_folds, &rng);
  Folds folds = stratified_folds(search_set, report.n_class, requested_folds, weights,
                                 options.balance_classes, &rng);
  report.n_search = int32_t(search_set.rows.size());
  report.folds = folds.count;
  if (!libsvm_accepts(impl->problem, options, weights, error)) return false;

  const int32_t threads = std::max(1, options.threads);
  report.threads = threads;
  const Clock::time_point search_start = Clock::now();
  const CrossValidation cv(impl->problem, search_set, folds, options, report.n_class, threads);
  GridSearch search(cv, options);
  report.grid_extensions = search_grid(&search, options);
  report.search_seconds = seconds_since(search_start);
  report_choice(search, search_set, folds.count, &report);

  const Clock::time_point final_start = Clock::now();
  if (!train_final_model(data, options, weights, impl.get(), &report, error)) return false;
  if (!svm_model_to_spec(*impl->model, data.n_in, impl->mean, impl->std_dev, spec, error)) return false;
  report.n_sv = spec->n_sv;
  report.final_seconds = seconds_since(final_start);
  report.total_seconds = seconds_since(start);

  if (libsvm_out) libsvm_out->impl_ = std::move(impl);
  if (report_out) *report_out = std::move(report);
  return true;
}

std::string format_guard_report(const GuardReport& r) {
  std::string out = "guard: " + std::to_string(r.n_train) + " points x " +
                    std::to_string(r.n_in) + " inputs, " + std::to_string(r.n_class) +
                    (r.n_class == 1 ? " class" : " classes") + " (";
  for (int32_t c = 0; c < r.n_class; ++c)
    out += (c ? ", " : "") + std::string("mode ") + std::to_string(r.class_labels[c]) + ": " +
           std::to_string(r.class_counts[c]);
  out += ")";
  if (r.n_constant_inputs > 0)
    out += ", " + std::to_string(r.n_constant_inputs) + " constant inputs (std := 1)";
  out += "\n";
  if (r.single_class) {
    out += "guard: single class, no SVM: always predicts mode " +
           std::to_string(r.class_labels[0]) + "\n";
    return out;
  }
  out += "guard: grid search " + std::to_string(r.grid.size()) + " points (" +
         std::to_string(r.grid_extensions) + " border extensions), " +
         std::to_string(r.folds) + "-fold CV on " + std::to_string(r.n_search) + " points, " +
         std::to_string(r.threads) + " threads, class weights " +
         (r.class_weights ? "balanced" : "off") + ": " + format_number(r.search_seconds) + " s (" +
         format_number(r.search_cpu_seconds) + " s CPU)\n";
  out += "guard: C = " + format_log2(r.log2_c) + ", gamma = " + format_log2(r.log2_gamma) +
         ", CV accuracy " + format_number(r.cv_accuracy) + " (balanced " +
         format_number(r.cv_balanced_accuracy) + "; recall";
  for (int32_t c = 0; c < r.n_class; ++c)
    out += " " + std::to_string(r.class_labels[c]) + ":" + format_number(r.cv_recall[c]);
  out += ")\n";
  out += "guard: final model " + std::to_string(r.n_sv) + " support vectors, training accuracy " +
         format_number(r.train_accuracy) + ", " + format_number(r.final_seconds) + " s (total " +
         format_number(r.total_seconds) + " s)\n";
  return out;
}

}  // namespace hgp
