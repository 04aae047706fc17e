// baseline_mgp.cpp - manifold GP: MLP features under an SE-ARD kernel, trained jointly on the
// exact marginal likelihood with Ceres LBFGS.
#include "baseline_mgp.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

#include "elapsed_time.hpp"
#include "gp_marginal_likelihood.hpp"
#include "numeric_constants.hpp"
#include "parallel_for.hpp"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace hgp {
namespace {

// Flushes subnormal results and operands to zero on this thread while alive (x86 MXCSR FTZ and
// DAZ). Learnt features spread far apart relative to a short lengthscale put kernel entries
// and the products in K^-1 o K_f into the subnormal range, where x86 arithmetic is ~100x slower:
// one velocity output of the sliding mass took 2 s instead of 0.13 s per evaluation. Values
// below 2.2e-308 change nothing else.
class FlushSubnormals {
 public:
#if defined(__SSE2__)
  FlushSubnormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040u); }
  ~FlushSubnormals() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#endif
};

// NLML + the soft box on the kernel hyperparameters, as Ceres sees it.
class PenalisedMgp final : public ceres::FirstOrderFunction {
 public:
  PenalisedMgp(MgpNlml* objective, const LogHyperBox* box, int* evaluations)
      : objective_(objective), box_(box), evaluations_(evaluations) {}
  bool Evaluate(const double* params, double* cost, double* gradient) const override {
    ++*evaluations_;
    double value = 0;
    if (!objective_->evaluate(params, &value, gradient)) return false;
    const int at = objective_->hyper_offset();
    value += soft_box_penalty(*box_, params + at, gradient ? gradient + at : nullptr);
    if (!std::isfinite(value)) return false;
    *cost = value;
    return true;
  }
  int NumParameters() const override { return objective_->num_parameters(); }

 private:
  MgpNlml* objective_;
  const LogHyperBox* box_;
  int* evaluations_;
};

MgpOutput train_output(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                       double y_scale, const MgpOptions& options, std::uint64_t seed) {
  const auto start = std::chrono::steady_clock::now();
  const int q = mlp.shape().n_out, n = static_cast<int>(y.size());
  MgpOutput out;
  MgpNlml objective(mlp, x, y);
  const LogHyperBox box = make_log_box(options.box, q, n, options.box.noise_var_min);
  double best_value = std::numeric_limits<double>::infinity();
  std::vector<double> best;
  for (int r = 0; r < std::max(1, options.restarts); ++r) {
    std::mt19937_64 rng(mix_seed(seed, std::uint64_t(r)));
    std::vector<double> params(objective.num_parameters());
    mlp.initialize(&rng, params.data());
    const int h = objective.hyper_offset();
    for (int i = 0; i < q; ++i) params[h + i] = 0.0;  // l = 1 on features of order 1
    params[h + q] = 0.0;                               // s_f^2 = 1 (unit target variance)
    params[h + q + 1] = std::log(0.1);                 // s_n^2 = 0.1

    ceres::GradientProblemSolver::Options solver;
    solver.line_search_direction_type = ceres::LBFGS;
    solver.use_approximate_eigenvalue_bfgs_scaling = true;
    solver.max_num_iterations = std::max(1, options.iterations);
    solver.function_tolerance = 1e-9;
    solver.logging_type = ceres::SILENT;
    solver.minimizer_progress_to_stdout = false;
    ceres::GradientProblem problem(new PenalisedMgp(&objective, &box, &out.evaluations));
    ceres::GradientProblemSolver::Summary summary;
    ceres::Solve(solver, problem, params.data(), &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
    out.message = summary.message;
    const bool usable = summary.IsSolutionUsable() && std::isfinite(summary.final_cost);
    out.restart_values.push_back(usable ? summary.final_cost : kNaN);
    if (usable && summary.final_cost < best_value) {
      best_value = summary.final_cost;
      best = params;
      out.best_restart = r;
    }
  }
  double value = 0;
  if (out.best_restart < 0 || !objective.evaluate(best.data(), &value, nullptr)) {
    out.ok = false;
    out.message = "every restart failed (last: " + out.message + ")";
    return out;
  }
  out.ok = true;
  out.params = best;
  out.nlml = value + n * std::log(y_scale);
  out.scaled_features = objective.scaled_features();
  out.cholesky = objective.cholesky();
  out.alpha = objective.alpha();
  out.signal_var = std::exp(best[objective.hyper_offset() + q]);
  out.noise_var = std::exp(best[objective.hyper_offset() + q + 1]);
  out.seconds = seconds_since(start);
  return out;
}

}  // namespace

MgpNlml::MgpNlml(const Mlp& mlp, Eigen::MatrixXd inputs, Eigen::VectorXd targets)
    : mlp_(mlp),
      features_(mlp.shape().n_out),
      n_(static_cast<int>(targets.size())),
      x_(std::move(inputs)),
      y_(std::move(targets)) {}

bool MgpNlml::evaluate(const double* params, double* value, double* gradient) {
  const int n_params = num_parameters(), h = hyper_offset(), q = features_;
  for (int i = 0; i < n_params; ++i)
    if (!std::isfinite(params[i])) return false;
  Eigen::VectorXd inv_l(q);
  for (int i = 0; i < q; ++i) inv_l[i] = std::exp(-params[h + i]);
  const double signal_var = std::exp(params[h + q]), noise_var = std::exp(params[h + q + 1]);
  if (!inv_l.allFinite() || !(signal_var > 0) || !(noise_var > 0) || !std::isfinite(signal_var) ||
      !std::isfinite(noise_var))
    return false;

  mlp_.forward(params, x_, &cache_);
  scaled_.noalias() = cache_.output().transpose() * inv_l.asDiagonal();  // (n x q)
  if (!scaled_.allFinite()) return false;
  sq_norm_ = scaled_.rowwise().squaredNorm();
  se_kernel_scaled(scaled_, sq_norm_, scaled_, sq_norm_, signal_var, &k_f_);
  k_f_.diagonal().setConstant(signal_var);
  double jitter = 0;
  if (!cholesky_with_jitter(k_f_, noise_var, signal_var, 0.0, &chol_, &jitter, &jitter_escalations_))
    return false;
  alpha_ = chol_.triangularView<Eigen::Lower>().solve(y_);
  chol_.triangularView<Eigen::Lower>().transpose().solveInPlace(alpha_);
  const double log_det = 2 * chol_.diagonal().array().log().sum();
  const double nlml = 0.5 * y_.dot(alpha_) + 0.5 * log_det + 0.5 * n_ * kLog2Pi;
  if (!std::isfinite(nlml) || !alpha_.allFinite()) return false;
  *value = nlml;
  if (gradient == nullptr) return true;

  // W = K^-1 - a a^T, then V = W o K_f (see the header for every contraction below).
  w_.setIdentity(n_, n_);
  chol_.triangularView<Eigen::Lower>().solveInPlace(w_);
  chol_.triangularView<Eigen::Lower>().transpose().solveInPlace(w_);
  w_.noalias() -= alpha_ * alpha_.transpose();
  gradient[h + q + 1] = 0.5 * noise_var * w_.trace();
  w_.array() *= k_f_.array();
  gradient[h + q] = 0.5 * w_.sum();
  const Eigen::VectorXd row_sum = w_.rowwise().sum();
  const Eigen::MatrixXd v_scaled = w_ * scaled_;  // (n x q)
  for (int i = 0; i < q; ++i)
    gradient[h + i] = scaled_.col(i).array().square().matrix().dot(row_sum) - scaled_.col(i).dot(v_scaled.col(i));
  // dNLML/dH (q x n), through S = H^T / l.
  const Eigen::MatrixXd d_scaled = -(scaled_.array().colwise() * row_sum.array()).matrix() + v_scaled;
  const Eigen::MatrixXd d_features = (d_scaled * inv_l.asDiagonal()).transpose();
  mlp_.backward(params, cache_, d_features, gradient);
  for (int i = 0; i < n_params; ++i)
    if (!std::isfinite(gradient[i])) return false;
  return true;
}

bool TrainedMgp::ok() const {
  if (outputs.empty()) return false;
  for (const MgpOutput& o : outputs)
    if (!o.ok) return false;
  return true;
}

int mgp_feature_count(const MgpOptions& options, int n_x) {
  return options.features > 0 ? options.features : (n_x <= 2 ? 2 : 3);
}

TrainedMgp train_mgp(const PairData& pairs, int n_x, const MgpOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  TrainedMgp model;
  model.n_in = pairs.n_in;
  model.n_out = pairs.n_out;
  model.n_available = pairs.n;
  MlpShape shape;
  shape.n_in = pairs.n_in;
  shape.hidden = options.hidden;
  shape.n_out = mgp_feature_count(options, n_x);
  shape.hidden_activation = options.activation;
  model.mlp = Mlp(shape);

  // The subsample (sorted, so the kept pairs stay in data order).
  std::vector<int> keep(pairs.n);
  std::iota(keep.begin(), keep.end(), 0);
  if (options.max_points > 0 && pairs.n > options.max_points) {
    std::mt19937_64 rng(mix_seed(options.seed, 0x5ab5ull));
    std::shuffle(keep.begin(), keep.end(), rng);
    keep.resize(options.max_points);
    std::sort(keep.begin(), keep.end());
  }
  const int n = static_cast<int>(keep.size());
  model.n_used = n;
  const Eigen::Map<const Eigen::MatrixXd> all_in(pairs.inputs.data(), pairs.n_in, pairs.n);
  const Eigen::Map<const Eigen::MatrixXd> all_out(pairs.targets.data(), pairs.n, pairs.n_out);
  Eigen::MatrixXd x(pairs.n_in, n), y(n, pairs.n_out);
  for (int a = 0; a < n; ++a) {
    x.col(a) = all_in.col(keep[a]);
    y.row(a) = all_out.row(keep[a]);
  }
  model.input_mean = x.rowwise().mean();
  model.input_std = ((x.colwise() - model.input_mean).array().square().rowwise().sum() / n).sqrt();
  for (int i = 0; i < pairs.n_in; ++i)
    if (!(model.input_std[i] > 1e-12 * (1 + std::abs(model.input_mean[i])))) model.input_std[i] = 1;
  model.output_mean = y.colwise().mean().transpose();
  model.output_scale = ((y.rowwise() - model.output_mean.transpose()).array().square().colwise().sum() / n)
                           .sqrt()
                           .transpose();
  for (int d = 0; d < pairs.n_out; ++d) model.output_scale[d] = std::max(model.output_scale[d], 1e-9);
  const Eigen::MatrixXd xs =
      ((x.colwise() - model.input_mean).array().colwise() / model.input_std.array()).matrix();

  model.outputs.assign(pairs.n_out, MgpOutput{});
  parallel_for(size_t(pairs.n_out), options.threads, [&](size_t output, int) {
      const FlushSubnormals flush;
      const int d = int(output);
      const Eigen::VectorXd yd = (y.col(d).array() - model.output_mean[d]) / model.output_scale[d];
      model.outputs[d] = train_output(model.mlp, xs, yd, model.output_scale[d], options,
                                      mix_seed(options.seed, 1000 + std::uint64_t(d)));
  });
  model.seconds = seconds_since(start);
  return model;
}

void predict_mgp(const TrainedMgp& model, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                 Eigen::MatrixXd* variance) {
  const FlushSubnormals flush;
  const int B = static_cast<int>(xu.cols()), q = model.mlp.shape().n_out;
  mean->resize(model.n_out, B);
  variance->resize(model.n_out, B);
  const Eigen::MatrixXd xs =
      ((xu.colwise() - model.input_mean).array().colwise() / model.input_std.array()).matrix();
  Eigen::MatrixXd k_star;
  for (int d = 0; d < model.n_out; ++d) {
    const MgpOutput& o = model.outputs[d];
    const int h = model.mlp.num_parameters();
    Eigen::VectorXd inv_l(q);
    for (int i = 0; i < q; ++i) inv_l[i] = std::exp(-o.params[h + i]);
    const Eigen::MatrixXd scaled = model.mlp.predict(o.params.data(), xs).transpose() * inv_l.asDiagonal();
    const Eigen::VectorXd sq = scaled.rowwise().squaredNorm();
    const Eigen::VectorXd train_sq = o.scaled_features.rowwise().squaredNorm();
    se_kernel_scaled(o.scaled_features, train_sq, scaled, sq, o.signal_var, &k_star);  // (n x B)
    const Eigen::VectorXd m = k_star.transpose() * o.alpha;
    o.cholesky.triangularView<Eigen::Lower>().solveInPlace(k_star);
    const Eigen::ArrayXd latent = (o.signal_var - k_star.colwise().squaredNorm().array().transpose()).max(0.0);
    const double s = model.output_scale[d];
    mean->row(d) = (model.output_mean[d] + s * m.array()).matrix().transpose();
    variance->row(d) = (s * s * (latent + o.noise_var)).matrix().transpose();
  }
}

bool run_mgp_baseline(const MgpBaselineOptions& options, BaselineResult* result, TrialSet* test,
                      std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (options.mgp.max_points < 0 || options.mgp.iterations < 1 || options.mgp.restarts < 1 ||
      options.mgp.hidden.empty()) {
    *error = "--max-points must be >= 0, --iterations and --restarts >= 1, --arch needs a hidden layer";
    return false;
  }
  if (!check_prediction_options(options.prediction, error)) return false;
  BaselineInputs inputs;
  PairData pairs;
  if (!load_baseline_training(options.train_path, options.test_path, options.scenario_path, "the mGP",
                              &inputs, &pairs, error))
    return false;
  const double load_seconds = seconds_since(start);
  const double train_cpu0 = process_cpu_seconds();
  const TrainedMgp model = train_mgp(pairs, inputs.scenario.n_x, options.mgp);
  const double train_cpu = process_cpu_seconds() - train_cpu0;
  if (!model.ok()) {
    for (const MgpOutput& o : model.outputs)
      if (!o.ok) *error = "mGP training failed: " + o.message;
    return false;
  }
  const OneStepModel one_step = [&model](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                         Eigen::MatrixXd* variance) { predict_mgp(model, xu, mean, variance); };
  if (!predict_and_score(one_step, inputs, "mgp-baseline", options.train_path, options.test_path,
                         options.scenario_path, options.prediction, result, error))
    return false;

  std::vector<int> arch = options.mgp.hidden;
  arch.push_back(model.mlp.shape().n_out);
  nlohmann::json outputs = nlohmann::json::array();
  const int h = model.mlp.num_parameters(), q = model.mlp.shape().n_out;
  for (int d = 0; d < model.n_out; ++d) {
    const MgpOutput& o = model.outputs[d];
    std::vector<double> lengthscale(o.params.begin() + h, o.params.begin() + h + q);
    for (double& l : lengthscale) l = std::exp(l);
    const double s2 = model.output_scale[d] * model.output_scale[d];
    nlohmann::json restart_values = nlohmann::json::array();
    for (double v : o.restart_values) restart_values.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json());
    outputs.push_back({{"output", d},
                       {"feature_lengthscale", lengthscale},
                       {"signal_var", o.signal_var * s2},
                       {"noise_var", o.noise_var * s2},
                       {"nlml", o.nlml},
                       {"restart_objectives", restart_values},
                       {"best_restart", o.best_restart},
                       {"iterations", o.iterations},
                       {"evaluations", o.evaluations},
                       {"seconds", o.seconds},
                       {"termination", o.message}});
  }
  PredictionReport& r = result->report;
  r.details["mgp"] = {{"architecture", arch},
                      {"hidden_activation", activation_name(options.mgp.activation)},
                      {"output_activation", "identity"},
                      {"feature_maps", "one MLP + SE-ARD GP per output dimension"},
                      {"kernel", "SE-ARD on the MLP features"},
                      {"training", "joint exact log marginal likelihood, analytic gradients, Ceres LBFGS"},
                      {"iterations_per_restart", options.mgp.iterations},
                      {"restarts", options.mgp.restarts},
                      {"training_pairs", model.n_available},
                      {"used_pairs", model.n_used},
                      {"subsample", model.n_used < model.n_available
                                        ? "uniform without replacement (seeded) to max_points"
                                        : "none (all pairs)"},
                      {"max_points", options.mgp.max_points},
                      {"seed", options.mgp.seed},
                      {"outputs", outputs}};
  finish_baseline_report(start, load_seconds, model.seconds, train_cpu, &inputs, result, test);
  return true;
}

}  // namespace hgp
