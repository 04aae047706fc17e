// model_selection.hpp - `hgp-train fit --select`: K_max and the inducing-point count chosen
// from the data, by how well a model fitted without some trials predicts them.
//
// The score is the one the model is for: the long-term prediction NLL of Algorithm 2 (the
// runtime's rollout of the scenario's p(x_0), policy and horizon, as `hgp-train eval` computes
// it) on held-out trials, so the scenario must be the one the training trials were recorded
// under: scored against another controller's prediction, a held-out trial measures the
// controller mismatch rather than the model. The trials are split into folds of whole trials
// (steps of one trial are strongly correlated: holding out single steps would score a model on
// data it has almost seen). Every candidate (K_max, M) of the grid is fitted on all folds but
// one and scored on that one; its score is the mean over folds of the held-out NLL (mean over
// trials and steps), its spread the standard deviation over folds. The lowest mean wins; ties go to the earlier
// candidate of the grid (smaller K_max, then smaller M).
//
// What does not depend on a candidate is computed once per fold: the DPGMM and the transition
// table depend on K_max only, the guard on the labels only, so each fold runs K_max-many
// DPGMMs and guards and only the GP stage once per candidate. The DPGMM concentration alpha
// is not searched: with the truncation K_max searched, it changed no fit's mode count on the
// data checked (BENCHMARKS.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fit_pipeline.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {

struct SelectionOptions {
  // The grid. A K_max is tried only if every training fold has at least
  // min_rows_per_component clustering rows per component (K_max * that many): more components
  // than that only slice smooth motion into pieces too small to train a GP on.
  std::vector<int> kmax_candidates = {2, 4, 8};
  // No fewer than 32 inducing points: held-out trials of the training controller lie where
  // the training data are, where 16 points score as well as 32, so the score cannot see
  // what 16 lose away from the data, where a new controller drives the system (BENCHMARKS.md).
  std::vector<int> inducing_candidates = {32, 64};
  int min_rows_per_component = 20;
  int folds = 3;
  uint64_t seed = 1;      // fold assignment and the held-out rollouts' guard samples
  int mc_samples = 2000;  // guard samples per segment and step, as hgp-train eval
};

struct SelectionCandidate {
  int kmax = 0;
  int inducing = 0;
  bool ok = true;               // false: a fold's fit or rollout failed (failure says why)
  std::string failure;
  std::vector<double> fold_nll;   // (folds) held-out NLL, mean over the fold's trials and steps
  std::vector<double> fold_rmse;  // (folds) held-out RMSE of the most likely component
  std::vector<int> fold_modes;    // (folds) modes of the fold's model
  double nll_mean = 0;            // over folds
  double nll_std = 0;             // sample std over folds
  double rmse_mean = 0;
};

struct SelectionReport {
  std::vector<std::vector<int>> folds;          // held-out trial indices (into data.trials)
  std::vector<SelectionCandidate> candidates;   // grid order: K_max outer, inducing inner
  int chosen = -1;                              // index into candidates
  double seconds = 0;                           // wall time of the whole search
};

// Deals the trials, in a seeded random order, round-robin into `folds` disjoint folds that
// cover every trial. False with a one-line *error for fewer than 2 folds or fewer than 2
// trials per fold.
bool make_trial_folds(int n_trials, int folds, uint64_t seed, std::vector<std::vector<int>>* out,
                      std::string* error);

// Runs the search and fills *report; `base` gives every other fit option (threads, seeds,
// iterations, guard). False with a one-line *error for unusable input (too few trials or rows
// for the folds, held-out trials shorter than the scenario's horizon, dimensions that differ
// from the scenario's) or when every candidate failed.
bool select_fit_settings(const TrialSet& data, const Scenario& scenario, const FitOptions& base,
                         const SelectionOptions& options, SelectionReport* report, std::string* error,
                         const FitProgressFn& progress = {});

// The table of every candidate's score and the choice, for the terminal.
std::string format_selection_report(const SelectionReport& report);

// One line for the model's provenance: folds, every candidate's mean and spread, the choice.
std::string selection_provenance(const SelectionReport& report);

}  // namespace hgp
