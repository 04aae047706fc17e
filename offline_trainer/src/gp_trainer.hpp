// gp_trainer.hpp - hyperparameter training of multi-output GPs (independent outputs,
// zero mean around the training mean, SE-ARD kernel, Gaussian noise), many GPs at once
// on a pool of std::threads. One work item = one output of one GP, or with shared_kernel
// all outputs of one GP.
//
// Per output:
//   * inputs are standardised (per-dimension mean/std of the GP's training inputs) and
//     targets centred by their mean and scaled by their std; every hyperparameter is
//     learnt in those units and mapped back to natural units for export:
//       l_nat = l * input_std,  s_f,nat^2 = s_f^2 * y_scale^2,  s_n,nat^2 = s_n^2 * y_scale^2,
//       z_nat = z * input_std + input_mean,  NLML_nat = NLML + n log(y_scale).
//     NLML_nat is exactly the NLML of the centred natural targets (input scaling does not
//     change a likelihood), i.e. sklearn's GaussianProcessRegressor(normalize_y=False)
//     fitted to y - mean(y).
//   * n <= max_inducing: exact GP (gp_marginal_likelihood.hpp). Every start runs LBFGS
//     for up to max_iterations; the best penalised objective wins.
//   * n > max_inducing: VFE with M = max_inducing inducing points (sparse_gp_trainer.hpp,
//     which says why VFE). Inducing inputs start at k-means centres (shared by the GP's
//     outputs); each start optimises the hyperparameters only, for restart_iterations;
//     the best start is then refined jointly over hyperparameters and inducing inputs
//     for joint_iterations.
//   * Starts: "default" (l = sqrt(D), s_f^2 = 1, s_n^2 = 0.1), "noise-heavy"
//     (l = 2 sqrt(D), s_f^2 = 0.3, s_n^2 = 0.7: most of the variance called noise, so the
//     optimiser reaches the smooth, mean-reverting explanation first; docs/DESIGN.md §4 saw the
//     other starts stall in a "fit the noise" local optimum), "low-noise"
//     (l = sqrt(D) / 2, s_n^2 = 1e-3), then random_starts seeded random ones.
//     l = sqrt(D) because standardised points are ~sqrt(2D) apart: l = 1 in 21-D would
//     start from an almost diagonal kernel matrix with vanishing gradients.
//   * shared_kernel: the outputs of a GP share one set of lengthscales (and inducing
//     inputs) and keep their own s_f^2 and s_n^2, all fitted on the sum of the outputs'
//     objectives (shared_kernel_objective.hpp; sparse: shared_vfe_bound.hpp, which
//     factorises the shared kernel once) with the same starts (every output starting from
//     the start's s_f^2 and s_n^2), stages and box (applied to each output's parameters).
//     Lengthscales are in the GP's standardised input units, common to its outputs, so
//     sharing them means the same kernel in natural units too; the exported outputs carry
//     bitwise identical lengthscale and inducing arrays, which is how the runtime can tell.
//
// Cost: an exact output's evaluation is cubic in its points, a sparse one's linear, which
// is why modes above M points go sparse; the iteration caps (3 starts x 15 + 60 joint
// iterations, ~150 evaluations) trade the joint stage's slow last gains for time
// (BENCHMARKS.md section 12 has the timings).
//
// Bounds: a soft box, not priors and not a clamp. Ceres' GradientProblemSolver has no
// bound constraints, and clamping inside Evaluate gives the line search flat,
// inconsistent gradients. A prior (log-normal/Gamma) would move every optimum, also the
// well-determined ones, away from the maximum likelihood the paper uses (and sklearn
// computes). The box adds 0.5 * wall_weight * n * (distance outside [lo, hi])^2 per
// log-hyperparameter: zero inside, so interior optima are exactly maximum likelihood,
// and C1 outside, so LBFGS sees a smooth wall. It keeps K well conditioned (noise floor),
// stops ARD lengthscales of irrelevant inputs drifting to infinity (each drift step costs
// iterations) and rules out degenerate lengthscales below the data's resolution. The
// wall's stiffness scales with n because the likelihood's gradient does: the overshoot
// past a bound is ~ 1 / (2 wall_weight) in log units at worst. Reported NLMLs exclude
// the penalty.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gp_marginal_likelihood.hpp"
#include "gp_builder.hpp"

namespace hgp {

// One GP's training data (not copied: must outlive the call).
struct GpDataset {
  int n_in = 0;
  int n_out = 0;
  int n = 0;                        // training points
  const double* inputs = nullptr;   // (n_in x n), column a = point a
  const double* targets = nullptr;  // (n x n_out), column d = output d
  std::string name;                 // for progress and messages, e.g. "mode 2"
};

// The soft box, in standardised units (inputs / input_std, targets / y_scale).
struct GpHyperBox {
  double lengthscale_min = 1e-2, lengthscale_max = 1e3;
  double signal_var_min = 1e-6, signal_var_max = 1e3;
  double noise_var_min = 1e-6, noise_var_max = 10;
  double wall_weight = 10;  // per training point, per unit log distance squared
};

struct GpTrainOptions {
  int max_inducing = 64;           // M; a GP with more points is trained sparse (VFE); 0 = never
  // Iteration caps (see the timing note in the file comment).
  int max_iterations = 200;        // exact: LBFGS iterations per start (converges well before)
  int restart_iterations = 15;     // sparse: hyperparameter-only LBFGS iterations per start
  int joint_iterations = 60;       // sparse: joint hyperparameter + inducing input iterations
  int random_starts = 0;           // random starts on top of the three fixed ones
  uint64_t seed = 1;               // every start and k-means draws from streams of this
  double function_tolerance = 1e-7;  // Ceres' relative cost-change test
  bool eigenvalue_scaling = true;  // LBFGS initial inverse Hessian s'y/y'y (Oren) instead of I
  double kuu_jitter = 1e-6;        // sparse: K_uu jitter relative to s_f^2 (also exported)
  double exact_export_jitter = 1e-10;  // exact: jitter of K_uu = K_ff in the exported form
  double min_target_std = 1e-9;    // natural units: y_scale = max(std(y), this)
  double min_noise_var = 0;        // natural units: raises the box's noise floor
  GpHyperBox box;
  bool shared_kernel = false;      // one kernel (lengthscales, inducing inputs) per GP
  int threads = 1;                 // worker threads; items are (GP, output) pairs or GPs
};

// Progress of one work item. Calls are serialised by the trainer (the callback need
// not be thread-safe) and arrive from worker threads.
struct GpProgress {
  int gp = 0;              // index into the sets passed to train_gps
  int output = 0;          // -1: all outputs of a shared kernel (every stage but "done")
  const char* stage = "";  // "start" (per-start LBFGS), "joint" (sparse refinement), "done"
  int start = 0;           // start index within the "start" stage
  int iteration = 0;       // LBFGS iteration (0 = initial point)
  double value = 0;        // penalised objective, standardised units ("done": NLML_nat)
};
using GpProgressFn = std::function<void(const GpProgress&)>;

struct TrainedGpOutput {
  GpHyper hyper;                    // natural units
  std::vector<double> inducing;     // (n_in x m) natural units; empty for an exact GP
  std::vector<double> log_params;   // the minimiser's parameters (standardised units)
  double nlml = 0;                  // NLML_nat (exact) or negative VFE bound (sparse), no penalty
  // The fields below up to `seconds` describe the output's work item: with a shared
  // kernel the same for all the GP's outputs, objectives summed over them.
  double objective = 0;             // minimised value: standardised NLML + box penalty
  int best_start = -1;
  std::vector<double> start_values; // objective after each start (NaN: start failed)
  int iterations = 0;               // LBFGS iterations, all stages
  int evaluations = 0;              // objective + gradient evaluations, all stages
  long jitter_escalations = 0;
  double jitter = 0;                // relative jitter the optimum needed (sparse: on K_uu)
  double seconds = 0;               // wall time of the work item on its worker
  bool ok = false;
  std::string message;              // why !ok, or Ceres' last termination message
};

struct TrainedGp {
  int n_in = 0, n_out = 0, n = 0;
  bool sparse = false;
  bool shared_kernel = false;       // outputs share lengthscales and inducing inputs
  int n_inducing = 0;               // m (= n when exact)
  std::vector<double> input_mean;   // (n_in)
  std::vector<double> input_std;    // (n_in)
  std::vector<double> output_mean;  // (n_out) training mean, the GP's constant mean
  std::vector<double> output_scale; // (n_out) y_scale
  std::vector<TrainedGpOutput> outputs;  // (n_out)
  double seconds = 0;               // summed worker time of its work items
  bool ok() const;
};

// A previous fit of the same GP, natural units (hgp-train fit --warm-start, warm_start.hpp).
// Training then runs from it alone: its hyperparameters are the one start, and when this fit
// is sparse with m = max_inducing as well, its inducing inputs replace the k-means ones.
struct GpWarmStart {
  std::vector<GpHyper> hyper;    // (n_out)
  int n_inducing = 0;            // m of `inducing`; 0 = none (an exact previous fit)
  std::vector<double> inducing;  // (n_in x m x n_out), column-major per output
};

// Trains every output of every set, options.threads at a time. Results do not depend on
// the thread count. An output whose every start fails is returned with ok = false (and
// the default start's hyperparameters) rather than throwing. warm (empty, or one entry per
// set, nullptr = cold): warm starts.
std::vector<TrainedGp> train_gps(const std::vector<GpDataset>& sets, const GpTrainOptions& options,
                                 const GpProgressFn& progress = {},
                                 const std::vector<const GpWarmStart*>& warm = {});
TrainedGp train_gp(const GpDataset& set, const GpTrainOptions& options,
                   const GpProgressFn& progress = {});

// Predictive mean and variance of noisy observations (latent variance + noise) at
// queries (n_in x n_query, column = point), natural units: mean, var are (n_query x n_out).
// data must be the set gp was trained on. Exact GPs predict exactly, sparse ones with
// the VFE equations, i.e. the same numbers the runtime computes from the exported spec.
bool predict_gp(const GpDataset& data, const TrainedGp& gp, const double* queries, int n_query,
                Eigen::MatrixXd* mean, Eigen::MatrixXd* var, std::string* error);

// --- Building blocks (exposed for tests) ---

// The soft box in log space for D inputs and n points: entries [0, D + 2) of lo/hi.
struct LogHyperBox {
  Eigen::VectorXd lo, hi;  // (D + 2)
  double weight = 0;       // wall_weight * n
};
LogHyperBox make_log_box(const GpHyperBox& box, int n_in, int n, double noise_floor_rel);
// Adds the box penalty's gradient to gradient[0, D + 2) (if not null); returns the penalty.
double soft_box_penalty(const LogHyperBox& box, const double* params, double* gradient);

// The fixed and random starts (D + 2 log-hyperparameters each), standardised units.
std::vector<Eigen::VectorXd> hyper_starts(int n_in, int random_starts, uint64_t seed);

}  // namespace hgp
