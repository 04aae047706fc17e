#include "gp_trainer.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <utility>

#include "numeric_constants.hpp"
#include "parallel_for.hpp"
#include "seed_mix.hpp"
#include "shared_kernel_objective.hpp"
#include "shared_vfe_bound.hpp"
#include "sparse_gp_trainer.hpp"

namespace hgp {
namespace {

// The soft box of every output on its own parameters, summed: a shared lengthscale meets
// one wall per output, as its likelihood gradient is a sum over the outputs.
double box_penalty(const SharedKernelObjective& objective, const std::vector<LogHyperBox>& boxes,
                   const double* params, double* gradient) {
  double penalty = 0;
  Eigen::VectorXd output_gradient;
  for (int k = 0; k < objective.num_outputs(); ++k) {
    const Eigen::VectorXd p = objective.output_params(params, k);
    if (gradient != nullptr) output_gradient.setZero(p.size());
    penalty += soft_box_penalty(boxes[size_t(k)], p.data(),
                                gradient != nullptr ? output_gradient.data() : nullptr);
    if (gradient != nullptr) objective.add_output_gradient(k, output_gradient.data(), gradient);
  }
  return penalty;
}

// Objective + soft box as Ceres sees it.
class PenalisedFunction final : public ceres::FirstOrderFunction {
 public:
  PenalisedFunction(SharedKernelObjective* objective, const std::vector<LogHyperBox>* boxes,
                    int* evaluations)
      : objective_(objective), boxes_(boxes), evaluations_(evaluations) {}
  bool Evaluate(const double* params, double* cost, double* gradient) const override {
    double value = 0;
    ++*evaluations_;
    if (!objective_->Evaluate(params, &value, gradient)) return false;
    value += box_penalty(*objective_, *boxes_, params, gradient);
    if (!std::isfinite(value)) return false;
    *cost = value;
    return true;
  }
  int NumParameters() const override { return objective_->NumParameters(); }

 private:
  SharedKernelObjective* objective_;
  const std::vector<LogHyperBox>* boxes_;
  int* evaluations_;
};

class IterationReporter final : public ceres::IterationCallback {
 public:
  explicit IterationReporter(std::function<void(int, double)> report) : report_(std::move(report)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    report_(summary.iteration, summary.cost);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::function<void(int, double)> report_;
};

struct MinimiseOutcome {
  bool usable = false;
  double value = kNaN;
  int iterations = 0;
  std::string message;
};

// LBFGS from *params (updated in place when the result is usable).
MinimiseOutcome minimise(SharedKernelObjective* objective, const std::vector<LogHyperBox>& boxes,
                         Eigen::VectorXd* params,
                         int max_iterations, const GpTrainOptions& train_options, int* evaluations,
                         const std::function<void(int, double)>& on_iteration) {
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = ceres::LBFGS;
  options.use_approximate_eigenvalue_bfgs_scaling = train_options.eigenvalue_scaling;
  options.max_num_iterations = std::max(1, max_iterations);
  options.function_tolerance = train_options.function_tolerance;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  IterationReporter reporter(on_iteration);
  if (on_iteration) options.callbacks.push_back(&reporter);

  ceres::GradientProblem problem(new PenalisedFunction(objective, &boxes, evaluations));
  ceres::GradientProblemSolver::Summary summary;
  Eigen::VectorXd trial = *params;
  ceres::Solve(options, problem, trial.data(), &summary);

  MinimiseOutcome outcome;
  outcome.iterations = static_cast<int>(summary.iterations.size());
  outcome.message = summary.message;
  if (summary.IsSolutionUsable() && std::isfinite(summary.final_cost) && trial.allFinite()) {
    outcome.usable = true;
    outcome.value = summary.final_cost;
    *params = trial;
  }
  return outcome;
}

// A GP's data in the units the objectives work in.
struct PreparedGp {
  bool valid = false;
  std::string error;
  bool sparse = false;
  Eigen::MatrixXd x;   // (n x D) standardised inputs
  Eigen::MatrixXd y;   // (n x n_out) centred, scaled targets
  Eigen::MatrixXd z0;  // (D x m) k-means inducing inputs (sparse only)
  // Warm start (standardised units): per output its inducing inputs (D x m; empty: z0) and
  // log-hyperparameters (D + 2; empty: the cold starts).
  std::vector<Eigen::MatrixXd> warm_z0;
  std::vector<Eigen::VectorXd> warm_hyper;
  const Eigen::MatrixXd& inducing_start(int out) const {
    return warm_z0.empty() ? z0 : warm_z0[size_t(out)];
  }
};

PreparedGp prepare(const GpDataset& set, const GpTrainOptions& options, uint64_t seed,
                   const GpWarmStart* warm, TrainedGp* result) {
  PreparedGp prep;
  result->n_in = set.n_in;
  result->n_out = set.n_out;
  result->n = set.n;
  result->outputs.assign(std::max(0, set.n_out), TrainedGpOutput{});
  if (set.n_in <= 0 || set.n_out <= 0 || set.n <= 0 || set.inputs == nullptr ||
      set.targets == nullptr) {
    prep.error = "GP '" + set.name + "': empty data (n_in, n_out and n must be positive)";
    return prep;
  }
  const Eigen::Map<const Eigen::MatrixXd> inputs(set.inputs, set.n_in, set.n);
  const Eigen::Map<const Eigen::MatrixXd> targets(set.targets, set.n, set.n_out);
  if (!inputs.allFinite() || !targets.allFinite()) {
    prep.error = "GP '" + set.name + "': non-finite training data";
    return prep;
  }
  const Eigen::VectorXd in_mean = inputs.rowwise().mean();
  Eigen::VectorXd in_std =
      ((inputs.colwise() - in_mean).array().square().rowwise().sum() / set.n).sqrt().matrix();
  // A constant input carries no information: scale 1 keeps it harmless.
  for (int i = 0; i < set.n_in; ++i)
    if (!(in_std(i) > 1e-12 * (1 + std::abs(in_mean(i))))) in_std(i) = 1;
  const Eigen::RowVectorXd out_mean = targets.colwise().mean();
  Eigen::RowVectorXd out_scale =
      ((targets.rowwise() - out_mean).array().square().colwise().sum() / set.n).sqrt().matrix();
  for (int d = 0; d < set.n_out; ++d) out_scale(d) = std::max(out_scale(d), options.min_target_std);

  prep.x = ((inputs.colwise() - in_mean).array().colwise() / in_std.array()).matrix().transpose();
  prep.y = ((targets.rowwise() - out_mean).array().rowwise() / out_scale.array()).matrix();
  prep.sparse = options.max_inducing > 0 && set.n > options.max_inducing;
  const bool warm_inducing = warm && prep.sparse && warm->n_inducing == options.max_inducing &&
                             warm->inducing.size() == size_t(set.n_in) * options.max_inducing * set.n_out;
  if (warm && int(warm->hyper.size()) == set.n_out) {
    for (int d = 0; d < set.n_out; ++d) {
      const GpHyper& h = warm->hyper[size_t(d)];
      if (int(h.lengthscale.size()) != set.n_in) {
        prep.warm_hyper.clear();
        break;
      }
      Eigen::VectorXd p(num_hyperparameters(set.n_in));
      for (int i = 0; i < set.n_in; ++i) p(i) = std::log(h.lengthscale[size_t(i)] / in_std(i));
      const double scale2 = out_scale(d) * out_scale(d);
      p(log_signal_index(set.n_in)) = std::log(h.signal_var / scale2);
      p(log_noise_index(set.n_in)) = std::log(h.noise_var / scale2);
      if (!p.allFinite()) {
        prep.warm_hyper.clear();
        break;
      }
      prep.warm_hyper.push_back(p);
    }
  }
  if (warm_inducing) {
    const int m = options.max_inducing;
    for (int d = 0; d < set.n_out; ++d) {
      const Eigen::Map<const Eigen::MatrixXd> z(warm->inducing.data() + size_t(d) * set.n_in * m, set.n_in, m);
      prep.warm_z0.push_back((z.colwise() - in_mean).array().colwise() / in_std.array());
    }
  } else if (prep.sparse) {
    prep.z0 = kmeans_inducing(prep.x, options.max_inducing, seed);
  }

  result->sparse = prep.sparse;
  result->shared_kernel = options.shared_kernel;
  result->n_inducing = prep.sparse ? options.max_inducing : set.n;
  result->input_mean.assign(in_mean.data(), in_mean.data() + set.n_in);
  result->input_std.assign(in_std.data(), in_std.data() + set.n_in);
  result->output_mean.assign(out_mean.data(), out_mean.data() + set.n_out);
  result->output_scale.assign(out_scale.data(), out_scale.data() + set.n_out);
  prep.valid = true;
  return prep;
}

double noise_floor_rel(const GpTrainOptions& options, double y_scale) {
  return std::max(options.box.noise_var_min, options.min_noise_var / (y_scale * y_scale));
}

// Natural-unit hyperparameters (and inducing inputs) from standardised parameters.
void to_natural(const TrainedGp& gp, int out, TrainedGpOutput* result) {
  const int d_in = gp.n_in;
  const double scale2 = gp.output_scale[out] * gp.output_scale[out];
  const std::vector<double>& p = result->log_params;
  result->hyper.lengthscale.resize(d_in);
  for (int i = 0; i < d_in; ++i) result->hyper.lengthscale[i] = std::exp(p[i]) * gp.input_std[i];
  result->hyper.signal_var = std::exp(p[log_signal_index(d_in)]) * scale2;
  result->hyper.noise_var = std::exp(p[log_noise_index(d_in)]) * scale2;
  result->inducing.clear();
  if (gp.sparse) {
    const int offset = num_hyperparameters(d_in);
    result->inducing.resize(static_cast<size_t>(d_in) * gp.n_inducing);
    for (int j = 0; j < gp.n_inducing; ++j)
      for (int i = 0; i < d_in; ++i)
        result->inducing[j * d_in + i] = p[offset + j * d_in + i] * gp.input_std[i] + gp.input_mean[i];
  }
}

// The objective of a work item: its outputs' exact NLMLs or VFE bounds on one kernel. A
// single output is its own objective; several sparse ones share the kernel's factorisation.
std::unique_ptr<SharedKernelObjective> make_objective(const PreparedGp& prep, const std::vector<int>& outs,
                                                      bool train_inducing, const GpTrainOptions& options) {
  const int n_in = static_cast<int>(prep.x.cols());
  if (prep.sparse && outs.size() > 1) {
    Eigen::MatrixXd targets(prep.y.rows(), Eigen::Index(outs.size()));
    for (size_t k = 0; k < outs.size(); ++k) targets.col(Eigen::Index(k)) = prep.y.col(outs[k]);
    return std::make_unique<SharedVfeBound>(prep.x, std::move(targets), prep.inducing_start(outs.front()),
                                            train_inducing, options.kuu_jitter);
  }
  std::vector<std::unique_ptr<GpObjective>> per_output;
  for (int out : outs) {
    Eigen::VectorXd targets = prep.y.col(out);
    if (prep.sparse)
      per_output.push_back(std::make_unique<VfeBound>(prep.x, std::move(targets), prep.inducing_start(out),
                                                      train_inducing, options.kuu_jitter));
    else
      per_output.push_back(std::make_unique<ExactGpNlml>(prep.x, std::move(targets)));
  }
  return std::make_unique<SharedKernelSum>(n_in, std::move(per_output));
}

// One work item: the outputs `outs` of one GP on one kernel (one output, or all of them
// with options.shared_kernel). Returns their results in the order of outs.
std::vector<TrainedGpOutput> train_item(const PreparedGp& prep, const TrainedGp& gp, int gp_index,
                                        const std::vector<int>& outs, const GpTrainOptions& options,
                                        uint64_t seed, const std::function<void(const GpProgress&)>& report) {
  const auto t0 = std::chrono::steady_clock::now();
  const int d_in = gp.n_in, n = gp.n, n_outs = static_cast<int>(outs.size());
  std::vector<LogHyperBox> boxes;
  for (int out : outs)
    boxes.push_back(make_log_box(options.box, d_in, n, noise_floor_rel(options, gp.output_scale[out])));
  std::vector<Eigen::VectorXd> starts;
  if (!prep.warm_hyper.empty()) {
    // One start, the previous fit (a shared kernel: the first output's lengthscales).
    Eigen::VectorXd warm = broadcast_hyper_start(prep.warm_hyper[size_t(outs.front())], d_in, n_outs);
    for (int k = 0; k < n_outs; ++k)
      warm.segment(d_in + kNumKernelScalars * k, kNumKernelScalars) =
          prep.warm_hyper[size_t(outs[size_t(k)])].segment(d_in, kNumKernelScalars);
    starts.push_back(warm);
  } else {
    for (const Eigen::VectorXd& start : hyper_starts(d_in, options.random_starts, seed))
      starts.push_back(broadcast_hyper_start(start, d_in, n_outs));
  }

  // What every output of the item shares: the starts, iterations, and the stages' outcome.
  TrainedGpOutput common;
  GpProgress progress;
  progress.gp = gp_index;
  progress.output = n_outs == 1 ? outs.front() : -1;
  auto on_iteration = [&](int iteration, double value) {
    progress.iteration = iteration;
    progress.value = value;
    report(progress);
  };

  // Stage 1: every start (exact: to convergence; sparse: hyperparameters only, Z = k-means).
  std::unique_ptr<SharedKernelObjective> objective = make_objective(prep, outs, false, options);
  const int stage1_iterations = prep.sparse ? options.restart_iterations : options.max_iterations;
  Eigen::VectorXd best = starts[0];
  double best_value = std::numeric_limits<double>::infinity();
  progress.stage = "start";
  for (size_t s = 0; s < starts.size(); ++s) {
    progress.start = static_cast<int>(s);
    Eigen::VectorXd params = starts[s];
    const MinimiseOutcome outcome =
        minimise(objective.get(), boxes, &params, stage1_iterations, options, &common.evaluations, on_iteration);
    common.iterations += outcome.iterations;
    common.start_values.push_back(outcome.value);
    common.message = outcome.message;
    if (outcome.usable && outcome.value < best_value) {
      best_value = outcome.value;
      best = params;
      common.best_start = static_cast<int>(s);
    }
  }
  common.ok = common.best_start >= 0;
  if (!common.ok) common.message = "every start failed (last: " + common.message + ")";

  // Stage 2 (sparse): hyperparameters and inducing inputs together.
  Eigen::VectorXd final_params = best;
  std::vector<long> escalations(size_t(n_outs), 0);
  if (prep.sparse) {
    const Eigen::MatrixXd& z0 = prep.inducing_start(outs.front());
    final_params.resize(best.size() + z0.size());
    final_params.head(best.size()) = best;
    final_params.tail(z0.size()) = Eigen::Map<const Eigen::VectorXd>(z0.data(), z0.size());
    std::unique_ptr<SharedKernelObjective> joint = make_objective(prep, outs, true, options);
    if (common.ok) {
      progress.stage = "joint";
      progress.start = common.best_start;
      const MinimiseOutcome outcome = minimise(joint.get(), boxes, &final_params, options.joint_iterations,
                                               options, &common.evaluations, on_iteration);
      common.iterations += outcome.iterations;
      if (outcome.usable) best_value = outcome.value;  // else: stage 1's best with Z = k-means
      common.message = outcome.usable ? outcome.message : "joint stage unusable: " + outcome.message;
    }
    for (int k = 0; k < n_outs; ++k) escalations[size_t(k)] += objective->output_jitter_escalations(k);
    objective = std::move(joint);
  }

  // The reported NLMLs are the plain objectives at the optimum, without the box.
  double value = kNaN;
  const bool evaluated = objective->Evaluate(final_params.data(), &value, nullptr);
  if (!evaluated) {
    common.ok = false;
    common.message = "objective fails at the returned parameters";
  }
  common.objective = common.ok ? best_value : kNaN;
  std::vector<TrainedGpOutput> results(size_t(n_outs), common);
  for (int k = 0; k < n_outs; ++k) {
    TrainedGpOutput& result = results[size_t(k)];
    const int out = outs[size_t(k)];
    if (evaluated) {
      result.nlml = objective->output_value(k) + n * std::log(gp.output_scale[out]);
      result.jitter = objective->output_jitter(k);
    } else {
      result.nlml = kNaN;
    }
    result.jitter_escalations = escalations[size_t(k)] + objective->output_jitter_escalations(k);
    const Eigen::VectorXd own = objective->output_params(final_params.data(), k);
    result.log_params.assign(own.data(), own.data() + own.size());
    to_natural(gp, out, &result);
    progress.stage = "done";
    progress.output = out;
    progress.iteration = result.iterations;
    progress.value = result.nlml;
    report(progress);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (TrainedGpOutput& result : results) result.seconds = seconds;
  return results;
}

}  // namespace

bool TrainedGp::ok() const {
  if (outputs.empty()) return false;
  for (const TrainedGpOutput& o : outputs)
    if (!o.ok) return false;
  return true;
}

LogHyperBox make_log_box(const GpHyperBox& box, int n_in, int n, double noise_floor) {
  LogHyperBox log_box;
  log_box.lo.resize(num_hyperparameters(n_in));
  log_box.hi.resize(num_hyperparameters(n_in));
  log_box.lo.head(n_in).setConstant(std::log(box.lengthscale_min));
  log_box.hi.head(n_in).setConstant(std::log(box.lengthscale_max));
  log_box.lo(log_signal_index(n_in)) = std::log(box.signal_var_min);
  log_box.hi(log_signal_index(n_in)) = std::log(box.signal_var_max);
  log_box.lo(log_noise_index(n_in)) = std::log(noise_floor);
  log_box.hi(log_noise_index(n_in)) = std::log(std::max(box.noise_var_max, noise_floor));
  log_box.weight = box.wall_weight * std::max(n, 1);
  return log_box;
}

double soft_box_penalty(const LogHyperBox& box, const double* params, double* gradient) {
  double penalty = 0;
  for (Eigen::Index i = 0; i < box.lo.size(); ++i) {
    const double excess = params[i] < box.lo(i) ? params[i] - box.lo(i)
                          : params[i] > box.hi(i) ? params[i] - box.hi(i)
                                                  : 0.0;
    penalty += 0.5 * box.weight * excess * excess;
    if (gradient != nullptr) gradient[i] += box.weight * excess;
  }
  return penalty;
}

std::vector<Eigen::VectorXd> hyper_starts(int n_in, int random_starts, uint64_t seed) {
  const double log_l = 0.5 * std::log(std::max(n_in, 1));
  auto make = [&](double log_lengthscale, double signal_var, double noise_var) {
    Eigen::VectorXd p(num_hyperparameters(n_in));
    p.head(n_in).setConstant(log_lengthscale);
    p(log_signal_index(n_in)) = std::log(signal_var);
    p(log_noise_index(n_in)) = std::log(noise_var);
    return p;
  };
  std::vector<Eigen::VectorXd> starts;
  starts.push_back(make(log_l, 1.0, 0.1));                   // default
  starts.push_back(make(log_l + std::log(2.0), 0.3, 0.7));   // noise-heavy
  starts.push_back(make(log_l - std::log(2.0), 1.0, 1e-3));  // low-noise
  std::mt19937_64 rng(splitmix64_first(seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(std::log(1e-3), std::log(0.5));
  for (int r = 0; r < random_starts; ++r) {
    Eigen::VectorXd p(num_hyperparameters(n_in));
    for (int i = 0; i < n_in; ++i) p(i) = log_l + 0.7 * normal(rng);
    p(log_signal_index(n_in)) = 0.5 * normal(rng);
    p(log_noise_index(n_in)) = uniform(rng);
    starts.push_back(p);
  }
  return starts;
}

std::vector<TrainedGp> train_gps(const std::vector<GpDataset>& sets, const GpTrainOptions& options,
                                 const GpProgressFn& progress, const std::vector<const GpWarmStart*>& warm) {
  std::vector<TrainedGp> results(sets.size());
  std::vector<PreparedGp> prepared(sets.size());
  struct Item {
    int gp;
    std::vector<int> outs;
    double cost;
  };
  std::vector<Item> items;
  for (size_t g = 0; g < sets.size(); ++g) {
    prepared[g] = prepare(sets[g], options, splitmix64_first(options.seed ^ (g * 0x51ED27ull)),
                          g < warm.size() ? warm[g] : nullptr, &results[g]);
    if (!prepared[g].valid) {
      for (TrainedGpOutput& o : results[g].outputs) o.message = prepared[g].error;
      continue;
    }
    const double n = sets[g].n, m = options.max_inducing;
    const double cost = prepared[g].sparse ? n * m * m : n * n * n;
    if (options.shared_kernel) {
      std::vector<int> outs(size_t(sets[g].n_out));
      for (int d = 0; d < sets[g].n_out; ++d) outs[size_t(d)] = d;
      items.push_back({static_cast<int>(g), outs, cost * sets[g].n_out});
    } else {
      for (int d = 0; d < sets[g].n_out; ++d) items.push_back({static_cast<int>(g), {d}, cost});
    }
  }
  // Largest first, so the last items to finish are short ones.
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& a, const Item& b) { return a.cost > b.cost; });

  std::mutex progress_mutex;
  auto report = [&](const GpProgress& p) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(p);
  };
  std::vector<double> item_seconds(items.size(), 0.0);
  parallel_for(items.size(), int(std::max<size_t>(options.threads, 1)), [&](size_t k, int) {
      const Item& item = items[k];
      const uint64_t seed =
          splitmix64_first(options.seed + kGoldenGamma * (1 + item.gp * 4099ull + item.outs.front()));
      std::vector<TrainedGpOutput> trained;
      try {
        trained = train_item(prepared[item.gp], results[item.gp], item.gp, item.outs, options, seed, report);
      } catch (const std::exception& e) {
        trained.assign(item.outs.size(), TrainedGpOutput{});
        for (TrainedGpOutput& o : trained) o.message = std::string("training failed: ") + e.what();
      }
      item_seconds[k] = trained.front().seconds;
      for (size_t j = 0; j < item.outs.size(); ++j)
        results[item.gp].outputs[size_t(item.outs[j])] = std::move(trained[j]);
  });

  for (TrainedGp& gp : results) gp.seconds = 0;
  for (size_t k = 0; k < items.size(); ++k) results[size_t(items[k].gp)].seconds += item_seconds[k];
  return results;
}

TrainedGp train_gp(const GpDataset& set, const GpTrainOptions& options, const GpProgressFn& progress) {
  return train_gps({set}, options, progress).front();
}

bool predict_gp(const GpDataset& data, const TrainedGp& gp, const double* queries, int n_query,
                Eigen::MatrixXd* mean, Eigen::MatrixXd* var, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (data.n_in != gp.n_in || data.n_out != gp.n_out || data.n != gp.n ||
      static_cast<int>(gp.outputs.size()) != gp.n_out)
    return fail("predict_gp: data and trained GP sizes differ");
  const Eigen::Map<const Eigen::MatrixXd> inputs(data.inputs, data.n_in, data.n);
  const Eigen::Map<const Eigen::MatrixXd> targets(data.targets, data.n, data.n_out);
  const Eigen::Map<const Eigen::VectorXd> in_mean(gp.input_mean.data(), gp.n_in);
  const Eigen::Map<const Eigen::VectorXd> in_std(gp.input_std.data(), gp.n_in);
  const Eigen::MatrixXd x =
      ((inputs.colwise() - in_mean).array().colwise() / in_std.array()).matrix().transpose();
  const Eigen::Map<const Eigen::MatrixXd> q_raw(queries, gp.n_in, n_query);
  const Eigen::MatrixXd q =
      ((q_raw.colwise() - in_mean).array().colwise() / in_std.array()).matrix().transpose();
  mean->resize(n_query, gp.n_out);
  var->resize(n_query, gp.n_out);
  const int n_hyper = num_hyperparameters(gp.n_in);
  for (int d = 0; d < gp.n_out; ++d) {
    const TrainedGpOutput& o = gp.outputs[d];
    if (static_cast<int>(o.log_params.size()) < n_hyper) return fail("predict_gp: untrained output");
    const double scale = gp.output_scale[d];
    const Eigen::VectorXd y = (targets.col(d).array() - gp.output_mean[d]) / scale;
    Eigen::VectorXd mu, latent;
    bool ok = false;
    if (gp.sparse) {
      const Eigen::Map<const Eigen::MatrixXd> z(o.log_params.data() + n_hyper, gp.n_in, gp.n_inducing);
      VfeBound vfe(x, y, z, false, std::max(o.jitter, 0.0));
      ok = vfe.Predict(o.log_params.data(), q, &mu, &latent);
    } else {
      ExactGpNlml exact(x, y);
      ok = exact.Predict(o.log_params.data(), q, &mu, &latent);
    }
    if (!ok) return fail("predict_gp: factorisation failed for output " + std::to_string(d));
    const double noise = std::exp(o.log_params[log_noise_index(gp.n_in)]);
    mean->col(d) = (gp.output_mean[d] + scale * mu.array()).matrix();
    var->col(d) = (scale * scale * (latent.array() + noise)).matrix();
  }
  return true;
}

}  // namespace hgp
