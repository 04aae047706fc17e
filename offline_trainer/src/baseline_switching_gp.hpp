// baseline_switching_gp.hpp - the paper's ablation "switching GP" (Fig. 6d; Calandra et al. 2015):
// per-mode GPs and a guard, a mode change just switches the dynamics. No reset maps, no
// transition table, no moment-matched mixture: particles, as the other baselines.
//
//   1. Modes: the DPGMM of hgp-train fit (same options, same clustering input: the features f,
//      or the states) labels every training row; pair (x_t, u_t) -> x_{t+1} belongs to mode
//      z_{t+1}, the label the guard learns to predict. A mode with fewer than min_mode_pairs
//      pairs has no GP of its own: its pairs go to the mode of x_t (or, if that one is small
//      too, to the largest mode), so the guard never predicts a mode without dynamics.
//   2. Per mode j, one multi-output GP on EVERY pair of mode j, switching pairs included:
//      (x_t, u_t) -> x_{t+1} - x_t (gp_trainer.hpp, sparse VFE above the inducing count). A
//      switching GP has no reset map, so the jumps at mode changes are part of the experts' data.
//   3. Guard: the libsvm C-SVC of hgp-train fit (guard_trainer.hpp) on (x_t, u_t) -> z_{t+1}.
//   4. Prediction (baseline_particles.hpp): each particle, at each step, is classified by the
//      guard and moved by that mode's GP, x' = x + m_j(x, u) + sqrt(v_j(x, u)) z; every label
//      is allowed (a gating network, not an automaton). Density per step: the baselines' DPGMM.
// How it differs from hgp-train baseline no-reset (hgp's Algorithm 2 with the reset maps
// replaced by the destination's dynamics): experts trained on all pairs rather than a mode's
// self pairs, no transition table, sampled particles rather than one moment-matched Gaussian
// per mode.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "baseline_particles.hpp"
#include "dpgmm.hpp"
#include "gp_trainer.hpp"
#include "guard_trainer.hpp"
#include "trial_csv.hpp"

namespace hgp {

struct SwitchingGpBaselineOptions {
  std::string train_path;
  std::string test_path;
  std::string scenario_path;
  BaselinePredictionOptions prediction;
  DpgmmOptions dpgmm;        // hgp-train fit's defaults (kmax 10, alpha 0.1)
  GpTrainOptions gp;         // hgp-train fit's defaults (64 inducing)
  GuardTrainOptions guard;   // hgp-train fit's grid
  int min_mode_pairs = 5;    // fewer pairs: the mode has no expert (step 1)
  int threads = 2;
};

// Step 1 on its own (exposed for tests): the mode of every pair of all_pairs(set) from the
// per-row labels (trials stacked), with small modes folded in as described; labels renumbered
// 0..K-1 in order of first appearance. *pairs_per_mode: (K).
std::vector<int32_t> switching_pair_modes(const TrialSet& set, const std::vector<int>& row_labels,
                                          int min_mode_pairs, std::vector<int>* pairs_per_mode);

// Reads the files, trains, predicts and scores. *test receives the test trials.
bool run_switching_gp_baseline(const SwitchingGpBaselineOptions& options, BaselineResult* result,
                               TrialSet* test, std::string* error);

}  // namespace hgp
