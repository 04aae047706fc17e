// fit_pipeline.hpp - Algorithm 1 end to end: trials -> DPGMM modes -> transition table ->
// per-mode dynamics GPs and per-transition reset-map GPs (trained together on a thread
// pool) -> SVM guard -> a ModelSpec the runtime's writer saves.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dpgmm.hpp"
#include "gp_trainer.hpp"
#include "guard_trainer.hpp"
#include "model_spec.hpp"
#include "label_postprocess.hpp"
#include "transition_table.hpp"
#include "trial_csv.hpp"
#include "warm_start.hpp"

namespace hgp {

struct FitOptions {
  DpgmmOptions dpgmm;                   // kmax, alpha, n_init, seed
  LabelPostprocessOptions postprocess;  // the authors' clean-up, off by default
  TransitionTableOptions transitions;   // rare-transition threshold
  GpTrainOptions gp;                    // inducing points, iterations, threads
  GuardTrainOptions guard;              // grid, folds, threads
  // A mode with fewer self pairs than this cannot fit lengthscales and noise: its dynamics
  // GP gets data-derived fixed hyperparameters (the rare-reset rule of transition_table.hpp
  // applied to dx), and inspect reports it as "fixed".
  int32_t min_learned_mode_pairs = 5;
  std::string name = "hgp-model";
  std::string data_path;                // recorded in the provenance
  const WarmStart* warm_start = nullptr;  // a refit from a previous model (warm_start.hpp)
};

// Wall time of each stage, seconds.
struct FitTimings {
  double read = 0, cluster = 0, table = 0, gps = 0, guard = 0, export_model = 0, total = 0;
};

struct FitReport {
  int32_t n_trials = 0, n_pairs = 0, n_modes = 0, n_transitions = 0;
  DpgmmResult dpgmm;
  LabelPostprocessReport postprocess;
  TransitionTable table;
  std::vector<TrainedGp> mode_gps;      // (n_modes)
  std::vector<TrainedGp> reset_gps;     // (n_transitions); untrained entries for fixed ones
  std::vector<bool> mode_fixed;         // (n_modes) dynamics GP with fixed hyperparameters
  GuardReport guard;
  LibsvmGuard libsvm_guard;             // libsvm's own model of the guard, for parity checks
  FitTimings timings;
  // With a warm start: the old mode each new mode was matched to (-1: trained cold), and how
  // many GPs started from an old one.
  std::vector<int> warm_mode_match;
  int32_t warm_gps = 0;
};

// One progress line (stage, item, detail) for the CLI; called from one thread at a time.
using FitProgressFn = std::function<void(const std::string& line)>;

// Runs Algorithm 1 on `data`. Returns false with a one-line reason (data too small to
// cluster, a factorisation that fails even with jitter, a libsvm error).
bool fit_hybrid_model(const TrialSet& data, const FitOptions& options, ModelSpec* model,
                      FitReport* report, std::string* error, const FitProgressFn& progress = {});

// The modes' labels per trial from a flat label vector (trials stacked in order).
std::vector<std::vector<int32_t>> labels_per_trial(const std::vector<int>& flat,
                                                   const std::vector<int>& trial_lengths);

// Stage times and the model summary, a few lines.
std::string format_fit_report(const FitReport& report);

}  // namespace hgp
