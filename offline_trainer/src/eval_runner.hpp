// eval_runner.hpp - long-term prediction of test trials and its report, for `hgp-train eval`
// (hgp's Algorithm 2 through the runtime) and, through PredictionReport, for the baselines:
// one JSON shape, one table, one plot for every method.
//
// What is predicted. The scenario's p(x_0), policy and horizon define ONE prediction; every test
// trial is scored against it. The paper predicts from p(x_0), not from a trial's own recorded
// x_0, and so does hgp: the test trials are draws from the same p(x_0) and policy, and using
// each trial's x_0 would score a different, easier question (conditioning on the start). A
// rollout is random only through the guard's Monte Carlo samples; --seeds R > 1 repeats it with
// seeds S, S+1, ... S+R-1 and pools the scores over them (per-seed scores are listed too), which
// shows how much the metrics depend on the sampling.
//
// Metrics (mixture_metrics.hpp): NLL with full covariances is the headline; NLL with diagonal
// covariances is reported next to it, and the median NLL beside the mean (one test point far
// outside a tight component can dominate a mean); RMSE = sqrt(mean over seeds, trials, steps
// 1..H and state dims of the squared error of the most likely component's mean). Calibration
// (calibration_metrics.hpp): coverage of the 1-, 2- and 3-sigma central intervals of each
// dimension's marginal, the PIT histogram and the CRPS.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calibration_metrics.hpp"
#include "mixture_metrics.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {

// One prediction (one seed) and its scores.
struct PredictionRun {
  std::uint64_t seed = 0;
  std::vector<GaussianMixture> steps;  // (H + 1) step 0 = p(x_0)
  PredictionScores scores;
  CalibrationScores calibration;       // coverage, PIT, CRPS (calibration_metrics.hpp)
  double predict_seconds = 0;          // wall time of the prediction itself
};

// Everything a method reports; written by prediction_report_json, printed by format_table.
struct PredictionReport {
  std::string method;               // "hgp", "gp-baseline"
  std::string model_path;           // model file (hgp) or training data (baselines)
  std::string model_checksum;       // "0x%08x" CRC32 of the model file (baselines: of the data file)
  std::string test_path;
  std::string scenario_path;
  int n_trials = 0;
  int horizon = 0;
  int n_x = 0;
  double dt = 0;
  std::vector<PredictionRun> runs;  // one per seed; runs[0]'s mixture goes into the JSON and plot
  nlohmann::json details;           // method-specific (rollout stats, GP hyperparameters, ...)
  nlohmann::json timings;           // seconds: load, train, predict, score, total

  // Scores pooled over runs (trials x (H * runs)).
  PredictionScores pooled() const;
  CalibrationScores pooled_calibration() const;
};

// The JSON document, the same for every method:
//   method, model {path, checksum}, test {path, n_trials}, scenario {path, horizon, dt, n_x},
//   metric_definitions {...},                         (the definitions above, as text)
//   nll_mean, nll_std, nll_median, nll_diag_mean, nll_diag_std, rmse   (pooled over seeds,
//   trials, steps), coverage_2sigma, crps_mean (the same pooling, also over state dims),
//   calibration {...} (calibration_json: coverage, PIT histogram, CRPS, per dim, the curve),
//   density_floor: null, floored_densities: 0, covariance_repairs,
//   seeds [..], per_seed [{seed, nll_mean, nll_std, nll_median, nll_diag_mean, nll_diag_std,
//                          rmse, coverage_2sigma, crps_mean, predict_seconds}],
//   per_step {t [1..H], nll_mean [H], nll_diag_mean [H], rmse [H] (pooled over seeds and trials),
//             mixture_seed, mixture [H+1] of [{mode, weight, mean [n_x], cov [n_x][n_x]}]},
//   timings {load, train (baselines), predict, score, total} (seconds),
//   details {...method specific: rollout statistics, GP hyperparameters, DPGMM settings}.
nlohmann::json prediction_report_json(const PredictionReport& report);

// A short table for the terminal.
std::string format_prediction_table(const PredictionReport& report);

// False with a one-line *error naming the score when a pooled score is not finite (a p(x0)
// far outside the data gives NLLs whose spread overflows): such a report says nothing.
bool check_report_finite(const PredictionReport& report, std::string* error);

// Writes JSON text to path (output_file.hpp); false with a one-line *error.
bool write_json_file(const std::string& path, const nlohmann::json& doc, std::string* error);

// Plot of Fig. 4a: writes the plot data next to png_path (png_path with ".json" appended) and runs
// `python3 plot_rollout.py DATA.json OUT.png` (data_file.hpp finds the script). `particles` (optional, baselines):
// (P) trajectories of (H + 1 x n_x) drawn as thin lines. False with a one-line *error.
// Calibration plot: observed against nominal coverage of the central intervals (one curve, this
// report's method, pooled over dims; plus its per-dim 1/2/3-sigma points): writes the report's
// method and calibration block to png_path + ".json" and runs `python3 plot_calibration.py
// DATA.json OUT.png` (plot_script.hpp; the script takes several such files, or --json reports,
// for one curve each).
bool draw_calibration_plot(const PredictionReport& report, const std::string& png_path,
                           const std::string& python, std::string* error);

bool draw_prediction_plot(const PredictionReport& report, const TrialSet& test,
                          const std::vector<Eigen::MatrixXd>& particles,
                          const std::string& png_path, const std::string& python, std::string* error);

struct EvalOptions {
  std::string model_path;
  std::string test_path;
  std::string scenario_path;
  int mc_samples = 2000;       // guard samples per segment and step (docs/DESIGN.md §4: 30 was far too few)
  int max_components = 0;      // segments kept per step; 0 = one per mode (the runtime's cap)
  int component_budget = 0;    // hgp_rollout_request.component_budget: 0 one Gaussian per mode
  bool variance_at_centre = false;  // GP variance at the UT centre only (the authors' choice)
  bool linearised = false;     // first-order propagation instead of the UT (HGP_PROPAGATE_LINEARISED)
  std::uint64_t seed = 1;      // first rollout seed
  int seeds = 1;               // rollouts with seeds seed .. seed + seeds - 1
  double deadline_ms = 0;      // per rollout from its start; 0 = none (a short rollout is an error)
  int pace_min_mc_samples = 0; // > 0 with a deadline: pace as hgpd does (hgp_rollout_request)
  double prune_weight = 0;     // hgp_rollout_request.prune_weight: 0 the runtime's default, < 0 none
  bool ignore_reset_maps = false;  // hgp_rollout_request.ignore_reset_maps (baseline no-reset)
};

// Loads the model, the test trials and the scenario, runs the rollouts and scores them. *test
// receives the test trials (for the plot). False with a one-line *error.
bool run_eval(const EvalOptions& options, PredictionReport* report, TrialSet* test,
              std::string* error);

// run_eval for a model given as its file's bytes (model_writer's write_model) and a scenario
// and test trials already read; options' paths are only copied into the report.
bool run_eval_in_memory(const std::vector<uint8_t>& model_bytes, const Scenario& scenario, const TrialSet& test,
                        const EvalOptions& options, PredictionReport* report, std::string* error);

// The mixtures of an hgp_rollout_result (steps 0..steps_written-1). Components of weight 0 are
// kept (the density skips them).
std::vector<GaussianMixture> mixtures_from_rollout(const struct hgp_rollout_result& result);

// "0x%08x" of the CRC32 of a trial CSV's bytes; false if unreadable.
bool file_checksum(const std::string& path, std::string* checksum, std::string* error);

}  // namespace hgp
