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

// The stages of fit_hybrid_model, for callers that fit many models on the same data and reuse
// what a setting does not change (model_selection.hpp: the modes depend on the DPGMM options
// only, the guard on the modes only, the GPs on both). Each returns false with a one-line
// reason; `progress` may be empty.

// 1-2. DPGMM, label clean-up and transition table: fills report's dpgmm, postprocess, table,
// n_trials, n_modes, n_pairs, n_transitions, warm_mode_match and timings.cluster / .table.
bool fit_modes(const TrialSet& data, const FitOptions& options, FitReport* report, std::string* error,
               const FitProgressFn& progress = {});

// 3. The dynamics GP of every mode and the reset map of every transition of `table`.
struct FittedGps {
  std::vector<GpSpec> specs;        // (n_modes + n_transitions): modes, then reset maps
  std::vector<TrainedGp> mode_gps;  // as FitReport's
  std::vector<TrainedGp> reset_gps;
  std::vector<bool> mode_fixed;
  int32_t warm_gps = 0;
  double seconds = 0;
};
bool fit_gps(const TrialSet& data, const FitOptions& options, const TransitionTable& table,
             const std::vector<int>& warm_mode_match, FittedGps* out, std::string* error,
             const FitProgressFn& progress = {});

// 4. The guard on every pair (x_t, u_t) -> mode of x_t+1. report and libsvm_guard may be null.
bool fit_guard(const TrialSet& data, const FitOptions& options, const TransitionTable& table, SvmSpec* guard,
               GuardReport* report, LibsvmGuard* libsvm_guard, std::string* error,
               const FitProgressFn& progress = {});

// 5. Everything of *model but its guard, provenance included, from the stages' results.
void assemble_model(const TrialSet& data, const FitOptions& options, const TransitionTable& table,
                    const std::vector<GpSpec>& specs, const GuardReport& guard, int32_t warm_gps, ModelSpec* model);

// The modes' labels per trial from a flat label vector (trials stacked in order).
std::vector<std::vector<int32_t>> labels_per_trial(const std::vector<int>& flat,
                                                   const std::vector<int>& trial_lengths);

// Stage times and the model summary, a few lines.
std::string format_fit_report(const FitReport& report);

}  // namespace hgp
