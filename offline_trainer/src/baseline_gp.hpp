// baseline_gp.hpp - the paper's GP baseline (Table I, "GP"): one SE-ARD multi-output GP on all
// training pairs, long-term prediction by particles, scored like hgp (eval_runner.hpp).
//
//   1. Training: every pair of every trial, (x_t, u_t) -> dx_t = x_{t+1} - x_t, one GP per output
//      (gp_trainer.hpp: zero mean around the training mean, SE-ARD, Gaussian noise, maximum
//      marginal likelihood). With more pairs than `inducing` it is Titsias' sparse VFE GP with
//      that many inducing points (as hgp-train fit trains large modes); inducing = 0 trains the
//      exact GP. The trained GP is exported through gp_export.hpp, so the prediction below uses
//      the runtime's predictive equations.
//   2. Propagation and 3. density: baseline_particles.hpp (shared by every baseline), with the
//      GP's predictive mean and variance (v including the learned noise) as the one-step model:
//      each particle is one sampled trajectory of the GP's one-step predictive distribution,
//      the density per step a DPGMM (kmax 5) fitted to the particles.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "baseline_particles.hpp"
#include "eval_runner.hpp"
#include "gp_trainer.hpp"
#include "model_spec.hpp"
#include "particle_mixture.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {

struct GpBaselineOptions {
  std::string train_path;
  std::string test_path;
  std::string scenario_path;
  int particles = 50;           // the paper's 50
  int inducing = 256;           // sparse VFE above this many training pairs; 0 = exact GP
  int gp_iterations = 100;      // LBFGS iterations per start
  std::uint64_t seed = 1;       // first prediction seed (the GP's training seed too)
  int seeds = 1;                // predictions with seeds seed .. seed + seeds - 1 (one trained GP)
  int threads = 2;              // GP training threads (one per output)
  ParticleMixtureOptions mixture;  // per-step DPGMM: kmax 5, alpha 0.1, reg_covar 1e-6
  bool covariance_floor = true;    // BaselinePredictionOptions::covariance_floor
};

// The baseline's prediction: the report (same shape as eval's) and the first seed's particles.
using GpBaselineResult = BaselineResult;

// Reads the files, trains the GP, predicts and scores. *test receives the test trials.
bool run_gp_baseline(const GpBaselineOptions& options, GpBaselineResult* result, TrialSet* test,
                     std::string* error);

// --- Building blocks (exposed for tests) ---

// PairData and all_pairs (the training set), psd_sqrt: baseline_particles.hpp.

// Predictive mean and variance (noise included) of an exported GP at one input xu (n_in), with
// the runtime's equations (lib/src/gp_predict.hpp). mean, variance: (n_out).
void predict_gp_spec(const GpSpec& gp, const Eigen::VectorXd& xu, Eigen::VectorXd* mean,
                     Eigen::VectorXd* variance);

// The exported GP as the particles' one-step model (predict_gp_spec per particle); gp must
// outlive the model.
OneStepModel gp_one_step_model(const GpSpec& gp);

// P sampled trajectories (each (H + 1 x n_x)) of the GP under the scenario, as in step 2 above.
std::vector<Eigen::MatrixXd> propagate_particles(const GpSpec& gp, const Scenario& scenario,
                                                 int n_particles, std::uint64_t seed);

}  // namespace hgp
