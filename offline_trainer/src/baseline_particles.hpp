// baseline_particles.hpp - what every baseline (gp, mgp, uann: the paper's Tables I and II)
// shares: reading the files, the all-pairs training set, propagating particles through a
// one-step predictive model, and turning the particles into the report hgp-train eval writes.
//
//   1. Training set: every consecutive pair of every trial, (x_t, u_t) -> dx_t = x_{t+1} - x_t.
//   2. Propagation: P particles x_0 ~ p(x_0); at each step u = clip(K_t x + k_t + e_t),
//      e_t ~ N(0, S_t), and x_{t+1} = x_t + m_p(x_t, u_t) + sqrt(v_p(x_t, u_t)) .* z, z ~ N(0, I),
//      with m_p, v_p the model's one-step predictive mean and variance of dx for particle p
//      (a model may treat particles differently: PETS' TS-infinity binds each to one member).
//      Each particle is one sampled trajectory. All particles of a step are predicted in one
//      batch (one call), so matrix models (a GP's kernel solves) do one BLAS-3 call per step.
//   3. Density: per step, a DPGMM (kmax 5) fitted to the particles, as a Gaussian mixture
//      (particle_mixture.hpp), each component's covariance floored at the median one-step
//      predictive variance of the step (floor_covariances; the unfloored NLL is in the JSON's
//      details.dpgmm.covariance_floor); steps 1..H scored with mixture_metrics.hpp and
//      calibration_metrics.hpp, the same code as eval.
// Randomness: particle p of prediction seed s draws from its own std::mt19937_64 seeded with
// mix(s, p), in a fixed order (x_0, then per step the policy noise and the model noise), so the
// particles do not depend on batching; the DPGMM of step t is seeded with mix(s, t).
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "eval_runner.hpp"
#include "elapsed_time.hpp"
#include "gp_trainer.hpp"
#include "particle_mixture.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {

// The one-model training set of a trial set: inputs (n_x + n_u x n) column-major [x_t; u_t],
// targets (n x n_x) column-major x_{t+1} - x_t, over every trial's consecutive pairs.
struct PairData {
  int n_in = 0, n_out = 0, n = 0;
  std::vector<double> inputs;   // (n_in x n)
  std::vector<double> targets;  // (n x n_out)
  GpDataset dataset(const std::string& name) const;
};
PairData all_pairs(const TrialSet& set);

// A symmetric square root A (A A^T = cov) of a PSD matrix (eigen-decomposition, negative
// eigenvalues from rounding clamped to 0).
Eigen::MatrixXd psd_sqrt(const Eigen::MatrixXd& cov);

// A one-step predictive model of dx for a batch of particles at step t:
//   xu (n_x + n_u x P), column p = [x; u] of particle p (P = all particles, in order);
//   *mean, *variance (n_x x P): the Gaussian predictive mean and variance (noise included) of dx.
// Called once per step, t = 0 .. H-1, from one thread.
using OneStepModel = std::function<void(int t, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                        Eigen::MatrixXd* variance)>;

// P sampled trajectories (each (H + 1 x n_x)) of the model under the scenario (step 2 above).
// A particle that becomes non-finite stays so (the caller's density fit reports it).
// variance_median (optional): (n_x x H + 1), column t = the median over particles of the one-step
// predictive variance the step-t particles were sampled with (column 0 = 0: p(x_0)).
std::vector<Eigen::MatrixXd> propagate_particles(const OneStepModel& model, const Scenario& scenario,
                                                 int n_particles, std::uint64_t seed,
                                                 Eigen::MatrixXd* variance_median = nullptr);

// A different, reproducible seed per (seed, index): splitmix64 of both.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t index);

// The three files every baseline reads, checked against each other.
struct BaselineInputs {
  TrialSet train;
  TrialSet test;
  Scenario scenario;
  std::string train_checksum;  // "0x%08x" CRC32 of the training CSV
};
bool load_baseline_inputs(const std::string& train_path, const std::string& test_path,
                          const std::string& scenario_path, BaselineInputs* inputs,
                          std::string* error);

// load_baseline_inputs, then every consecutive training pair; false with a one-line *error
// when there are fewer than 2 pairs (`model` names the baseline in it, e.g. "the mGP").
bool load_baseline_training(const std::string& train_path, const std::string& test_path,
                            const std::string& scenario_path, const std::string& model,
                            BaselineInputs* inputs, PairData* pairs, std::string* error);

struct BaselinePredictionOptions {
  int particles = 50;            // the paper's 50
  std::uint64_t seed = 1;        // first prediction seed
  int seeds = 1;                 // predictions with seeds seed .. seed + seeds - 1
  ParticleMixtureOptions mixture;  // per-step DPGMM (its seed is set per step)
  bool covariance_floor = true;    // floor_covariances at the median one-step variance
};
// Checks the options (particles >= 2 and >= kmax, seeds >= 1); false with a one-line *error.
bool check_prediction_options(const BaselinePredictionOptions& options, std::string* error);

// A baseline's report (the same shape as eval's) and the first seed's particles (for the plot).
struct BaselineResult {
  PredictionReport report;
  std::vector<Eigen::MatrixXd> particles;  // (P) of (H + 1 x n_x), first seed
};

// Steps 2 and 3 for every seed: propagates, fits the per-step DPGMMs, scores against the test
// trials. Fills result->report's header (method, paths, checksum, sizes), runs, details
// "particles" and "dpgmm", and timings "predict", "predict_cpu" and "score" (seconds, summed
// over seeds; *_cpu = process CPU time, which a loaded shared machine inflates less than wall);
// `method` and `train_path` name the report. The caller adds its model's details and the
// load/train/total timings. False with a one-line *error (non-finite particles name the step).
// The timings every baseline reports besides predict_and_score's: load, train, train_cpu
// (left out when < 0: not measured) and total since `start`; hands the test trials to *test.
void finish_baseline_report(std::chrono::steady_clock::time_point start, double load_seconds,
                            double train_seconds, double train_cpu_seconds, BaselineInputs* inputs,
                            BaselineResult* result, TrialSet* test);

bool predict_and_score(const OneStepModel& model, const BaselineInputs& inputs,
                       const std::string& method, const std::string& train_path,
                       const std::string& test_path, const std::string& scenario_path,
                       const BaselinePredictionOptions& options, BaselineResult* result,
                       std::string* error);

}  // namespace hgp
