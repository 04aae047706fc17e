// guard_trainer.cpp - libsvm guard: standardisation, dense problems, seeded stratified k-fold grid
// search on std::threads, final training and the in-memory svm_model -> SvmSpec conversion.
#include "guard_trainer.hpp"
#include "parallel_for.hpp"
#include "elapsed_time.hpp"
#include "seed_mix.hpp"

#include <libsvm/svm.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "hgp/clock.hpp"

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

// ---- Training ---------------------------------------------------------------------------------

bool train_guard(const GuardData& data, const GuardTrainOptions& options, SvmSpec* spec,
                 GuardReport* report_out, std::string* error, LibsvmGuard* libsvm_out) {
  std::string local_error;
  if (!error) error = &local_error;
  const Clock::time_point start = Clock::now();

  if (!spec) { *error = "guard: no output spec"; return false; }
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
  svm_set_print_string_function(&libsvm_print_nothing);

  GuardReport report;
  report.n_train = data.n;
  report.n_in = data.n_in;
  report.class_weights = options.balance_classes;

  // Classes in ascending label order, with their members.
  std::map<int32_t, std::vector<int32_t>> members_by_label;
  for (int32_t t = 0; t < data.n; ++t) members_by_label[data.labels[t]].push_back(t);
  const int32_t n_class = int32_t(members_by_label.size());
  std::vector<std::vector<int32_t>> class_members;
  for (auto& [label, members] : members_by_label) {
    report.class_labels.push_back(label);
    report.class_counts.push_back(int32_t(members.size()));
    class_members.push_back(members);
  }
  report.n_class = n_class;

  auto impl = std::make_unique<LibsvmGuard::Impl>();
  report.n_constant_inputs = guard_standardisation(data, &impl->mean, &impl->std_dev);

  if (n_class == 1) {
    SvmSpec s;
    s.n_in = data.n_in;
    s.n_sv = 0;
    s.n_class = 1;
    s.gamma = 1.0 / data.n_in;
    s.input_mean = impl->mean;
    s.input_std = impl->std_dev;
    s.labels = {report.class_labels[0]};
    s.n_sv_per_class = {0};
    *spec = std::move(s);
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
  const DenseProblem& problem = impl->problem;
  SplitMix64 rng(options.seed);

  // Class weights from the full data, so CV and the final model weigh classes alike.
  std::vector<int> weight_label;
  std::vector<double> weight;
  if (options.balance_classes) {
    for (int32_t c = 0; c < n_class; ++c) {
      weight_label.push_back(report.class_labels[c]);
      weight.push_back(double(data.n) / (double(n_class) * report.class_counts[c]));
    }
  }

  // Search subsample, stratified; rare classes keep up to 2 * folds points.
  const int32_t requested_folds = std::max(2, options.folds);
  std::vector<std::vector<int32_t>> search_members = class_members;
  if (options.max_search_points > 0 && data.n > options.max_search_points) {
    const double fraction = double(options.max_search_points) / data.n;
    for (int32_t c = 0; c < n_class; ++c) {
      std::vector<int32_t>& m = search_members[c];
      const int32_t keep = std::min<int32_t>(
          int32_t(m.size()),
          std::max<int32_t>(2 * requested_folds, int32_t(std::lround(m.size() * fraction))));
      seeded_shuffle(&m, &rng);
      m.resize(keep);
      std::sort(m.begin(), m.end());
    }
  }
  std::vector<int32_t> search_points;   // ascending row indices into problem
  std::vector<int32_t> search_class;    // class index (into class_labels) of each search point
  {
    std::vector<std::pair<int32_t, int32_t>> rows;
    for (int32_t c = 0; c < n_class; ++c)
      for (int32_t r : search_members[c]) rows.emplace_back(r, c);
    std::sort(rows.begin(), rows.end());
    for (auto& [r, c] : rows) {
      search_points.push_back(r);
      search_class.push_back(c);
    }
  }
  const int32_t n_search = int32_t(search_points.size());
  const int32_t folds = std::min(requested_folds, n_search);
  report.n_search = n_search;
  report.folds = folds;

  // Stratified fold assignment: each class's points in seeded random order, dealt round-robin,
  // continuing the count across classes so the folds differ in size by at most one.
  std::vector<int32_t> fold_of(n_search);
  {
    std::vector<std::vector<int32_t>> positions(n_class);
    for (int32_t k = 0; k < n_search; ++k) positions[search_class[k]].push_back(k);
    int32_t dealt = 0;
    for (int32_t c = 0; c < n_class; ++c) {
      seeded_shuffle(&positions[c], &rng);
      for (int32_t k : positions[c]) fold_of[k] = dealt++ % folds;
    }
  }
  std::vector<std::vector<int32_t>> fold_train(folds), fold_test(folds);
  for (int32_t f = 0; f < folds; ++f)
    for (int32_t k = 0; k < n_search; ++k)
      (fold_of[k] == f ? fold_test[f] : fold_train[f]).push_back(k);

  std::vector<int32_t> search_class_count(n_class, 0);
  for (int32_t c : search_class) ++search_class_count[c];

  // Per fold, the weights of the classes its training part contains: libsvm warns on stderr
  // (not through the print function) about a weighted label that is absent.
  std::vector<std::vector<int>> fold_weight_label(folds);
  std::vector<std::vector<double>> fold_weight(folds);
  for (int32_t f = 0; f < folds && options.balance_classes; ++f) {
    std::vector<bool> present(n_class, false);
    for (int32_t k : fold_train[f]) present[search_class[k]] = true;
    for (int32_t c = 0; c < n_class; ++c)
      if (present[c]) {
        fold_weight_label[f].push_back(weight_label[c]);
        fold_weight[f].push_back(weight[c]);
      }
  }

  {  // libsvm's own parameter check, once, on the first grid point.
    svm_parameter param = make_parameter(std::exp2(options.log2_c[0]),
                                         std::exp2(options.log2_gamma[0]), options, &weight_label,
                                         &weight);
    std::vector<svm_node*> x{const_cast<svm_node*>(problem.row(0))};
    std::vector<double> y{problem.y[0]};
    svm_problem prob{1, y.data(), x.data()};
    if (const char* message = svm_check_parameter(&prob, &param)) {
      *error = std::string("guard: libsvm rejects the parameters: ") + message;
      return false;
    }
  }

  const int32_t threads = std::max(1, options.threads);
  report.threads = threads;
  // correct[point][fold][class]: held-out points of that class predicted right.
  auto evaluate = [&](const std::vector<std::pair<double, double>>& points) {
    const size_t n_tasks = points.size() * size_t(folds);
    std::vector<std::vector<int32_t>> correct(n_tasks, std::vector<int32_t>(n_class, 0));
    std::vector<double> cpu(n_tasks, 0.0);
    std::vector<std::vector<int32_t>> train_rows_of_thread(static_cast<size_t>(threads));
    parallel_for(n_tasks, threads, [&](size_t task, int thread) {
        std::vector<int32_t>& train_rows = train_rows_of_thread[size_t(thread)];
        const auto [log2_c, log2_gamma] = points[task / folds];
        const int32_t f = int32_t(task % folds);
        const double cpu_start = thread_cpu_seconds();
        svm_parameter param = make_parameter(std::exp2(log2_c), std::exp2(log2_gamma), options,
                                             &fold_weight_label[f], &fold_weight[f]);
        train_rows.clear();
        for (int32_t k : fold_train[f]) train_rows.push_back(search_points[k]);
        ModelPtr model = train_on(problem, train_rows, param);
        for (int32_t k : fold_test[f]) {
          const int32_t row = search_points[k];
          if (svm_predict(model.get(), problem.row(row)) == problem.y[row])
            ++correct[task][search_class[k]];
        }
        cpu[task] = thread_cpu_seconds() - cpu_start;
    });

    std::vector<GuardGridPoint> result;
    for (size_t g = 0; g < points.size(); ++g) {
      std::vector<int32_t> per_class(n_class, 0);
      GuardGridPoint p;
      for (int32_t f = 0; f < folds; ++f) {
        for (int32_t c = 0; c < n_class; ++c) per_class[c] += correct[g * folds + f][c];
        p.cpu_seconds += cpu[g * folds + f];
      }
      p.log2_c = points[g].first;
      p.log2_gamma = points[g].second;
      int32_t total = 0;
      double recall_sum = 0;
      for (int32_t c = 0; c < n_class; ++c) {
        total += per_class[c];
        recall_sum += double(per_class[c]) / search_class_count[c];
      }
      p.cv_accuracy = double(total) / n_search;
      p.cv_balanced_accuracy = recall_sum / n_class;
      result.push_back(p);
    }
    return std::make_pair(result, correct);
  };

  // Best = highest criterion; ties to the smaller C, then the smaller gamma (the smoother model).
  auto criterion = [&](const GuardGridPoint& p) {
    return options.balance_classes ? p.cv_balanced_accuracy : p.cv_accuracy;
  };
  auto better = [&](const GuardGridPoint& a, const GuardGridPoint& b) {
    if (criterion(a) != criterion(b)) return criterion(a) > criterion(b);
    if (a.log2_c != b.log2_c) return a.log2_c < b.log2_c;
    return a.log2_gamma < b.log2_gamma;
  };

  const Clock::time_point search_start = Clock::now();
  std::vector<GuardGridPoint> grid;
  std::vector<std::vector<int32_t>> all_correct;  // (grid.size() * folds) x n_class
  std::vector<std::pair<double, double>> all_points;
  // Evaluates the points not evaluated yet (in the given order) and appends them.
  auto add_points = [&](const std::vector<std::pair<double, double>>& candidates) {
    std::vector<std::pair<double, double>> fresh;
    for (const auto& p : candidates)
      if (std::find(all_points.begin(), all_points.end(), p) == all_points.end() &&
          std::find(fresh.begin(), fresh.end(), p) == fresh.end())
        fresh.push_back(p);
    if (fresh.empty()) return;
    auto [points, correct] = evaluate(fresh);
    grid.insert(grid.end(), points.begin(), points.end());
    all_correct.insert(all_correct.end(), correct.begin(), correct.end());
    all_points.insert(all_points.end(), fresh.begin(), fresh.end());
  };
  auto best_index = [&]() {
    size_t best = 0;
    for (size_t g = 1; g < grid.size(); ++g)
      if (better(grid[g], grid[best])) best = g;
    return best;
  };
  auto grid_step = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    double step = 0;
    for (size_t i = 1; i < v.size(); ++i)
      if (v[i] > v[i - 1] && (step == 0 || v[i] - v[i - 1] < step)) step = v[i] - v[i - 1];
    return step;
  };

  std::vector<double> cs = options.log2_c, gs = options.log2_gamma;
  std::sort(cs.begin(), cs.end());
  cs.erase(std::unique(cs.begin(), cs.end()), cs.end());
  std::sort(gs.begin(), gs.end());
  gs.erase(std::unique(gs.begin(), gs.end()), gs.end());
  auto cross = [](const std::vector<double>& c_values, const std::vector<double>& g_values) {
    std::vector<std::pair<double, double>> points;
    for (double lc : c_values)
      for (double lg : g_values) points.emplace_back(lc, lg);
    return points;
  };
  add_points(cross(cs, gs));

  // Best on the border of the grid, and strictly better than everything off that border: the
  // optimum may lie outside, so grow the grid by one step in that direction (a new row or
  // column), at most max_grid_extensions times per direction. A plateau (ties) does not grow it.
  const double step_c = grid_step(cs) > 0 ? grid_step(cs) : 2.0;
  const double step_g = grid_step(gs) > 0 ? grid_step(gs) : 2.0;
  int32_t grown[4] = {0, 0, 0, 0};  // C down, C up, gamma down, gamma up
  auto beats_interior = [&](const GuardGridPoint& b, bool along_c, double border) {
    for (const GuardGridPoint& p : grid)
      if ((along_c ? p.log2_c : p.log2_gamma) != border && criterion(p) >= criterion(b))
        return false;
    return true;
  };
  for (;;) {
    const GuardGridPoint b = grid[best_index()];
    std::vector<std::pair<double, double>> border;
    auto grow_c = [&](int direction) {  // 0 down, 1 up
      const double border_value = direction ? cs.back() : cs.front();
      if (cs.size() < 2 || b.log2_c != border_value ||
          grown[direction] >= options.max_grid_extensions || !beats_interior(b, true, border_value))
        return;
      ++grown[direction];
      if (direction) cs.push_back(cs.back() + step_c);
      else cs.insert(cs.begin(), cs.front() - step_c);
      for (const auto& p : cross({direction ? cs.back() : cs.front()}, gs)) border.push_back(p);
    };
    auto grow_g = [&](int direction) {
      const double border_value = direction ? gs.back() : gs.front();
      if (gs.size() < 2 || b.log2_gamma != border_value ||
          grown[2 + direction] >= options.max_grid_extensions ||
          !beats_interior(b, false, border_value))
        return;
      ++grown[2 + direction];
      if (direction) gs.push_back(gs.back() + step_g);
      else gs.insert(gs.begin(), gs.front() - step_g);
      for (const auto& p : cross(cs, {direction ? gs.back() : gs.front()})) border.push_back(p);
    };
    grow_c(0);
    grow_c(1);
    grow_g(0);
    grow_g(1);
    if (border.empty()) break;
    add_points(border);
  }
  report.grid_extensions = grown[0] + grown[1] + grown[2] + grown[3];

  if (options.refine) {
    const double hc = grid_step(cs) / 2, hg = grid_step(gs) / 2;
    const GuardGridPoint centre = grid[best_index()];
    std::vector<std::pair<double, double>> fine;
    for (int dc = -1; dc <= 1; ++dc)
      for (int dg = -1; dg <= 1; ++dg)
        fine.emplace_back(centre.log2_c + dc * hc, centre.log2_gamma + dg * hg);
    add_points(fine);
  }
  report.search_seconds = seconds_since(search_start);
  for (const GuardGridPoint& p : grid) report.search_cpu_seconds += p.cpu_seconds;

  const size_t best = best_index();
  report.log2_c = grid[best].log2_c;
  report.log2_gamma = grid[best].log2_gamma;
  report.c = std::exp2(report.log2_c);
  report.gamma = std::exp2(report.log2_gamma);
  report.cv_accuracy = grid[best].cv_accuracy;
  report.cv_balanced_accuracy = grid[best].cv_balanced_accuracy;
  report.cv_recall.assign(n_class, 0.0);
  for (int32_t f = 0; f < folds; ++f)
    for (int32_t c = 0; c < n_class; ++c)
      report.cv_recall[c] += double(all_correct[best * folds + f][c]) / search_class_count[c];
  report.grid = grid;

  // Final model on all data.
  const Clock::time_point final_start = Clock::now();
  {
    svm_parameter param = make_parameter(report.c, report.gamma, options, &weight_label, &weight);
    std::vector<int32_t> all_rows(data.n);
    for (int32_t t = 0; t < data.n; ++t) all_rows[t] = t;
    impl->model = train_on(problem, all_rows, param);
    if (!impl->model) {
      *error = "guard: libsvm returned no model";
      return false;
    }
    // The model keeps a shallow copy of param (libsvm never frees its weight arrays); they are
    // locals of this function, so drop the pointers before the model outlives them.
    impl->model->param.nr_weight = 0;
    impl->model->param.weight_label = nullptr;
    impl->model->param.weight = nullptr;
  }
  if (!svm_model_to_spec(*impl->model, data.n_in, impl->mean, impl->std_dev, spec, error))
    return false;
  report.n_sv = spec->n_sv;
  int32_t train_correct = 0;
  for (int32_t t = 0; t < data.n; ++t)
    if (svm_predict(impl->model.get(), problem.row(t)) == problem.y[t]) ++train_correct;
  report.train_accuracy = double(train_correct) / data.n;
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
