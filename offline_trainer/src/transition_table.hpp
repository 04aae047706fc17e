// transition_table.hpp - Algorithm 1, steps 2-4 bookkeeping: from the per-trial mode labels z,
// which pairs (x_t, u_t) -> x_{t+1} train which model.
//
//   self pairs of mode i     z_t = z_{t+1} = i    -> the dynamics GP of mode i
//                                                    (target x_{t+1} - x_t)
//   transition (i, j), i!=j  z_t = i, z_{t+1} = j -> the reset map r_ij (target x_{t+1}); T is
//                                                    every such (i, j) seen at least once
//   every pair               label z_{t+1}        -> the guard
//   z_0 of each trial                             -> the initial-mode prior p(z_0)
//
// Rare transitions (the reset-map rule). A reset map is a GP from n_x + n_u inputs; with fewer
// than `min_learned_samples` pairs (default 5) its ARD lengthscales and noise are not identifiable
// and a marginal-likelihood fit collapses (zero noise, lengthscales at a bound). Such a transition
// is kept in T (it was observed, and the guard may predict it) but marked ResetFit::kFixed: its GP
// is conditioned on its few samples with hyperparameters fixed from the data instead of fitted
// (fixed_reset_hyperparameters):
//   output mean_d  = mean of the samples' x_{t+1,d}
//   lengthscale_i  = std of input i over every pair leaving the source mode (z_t = from: its self
//                    pairs and all its transitions), i.e. how far a query may move within the
//                    situation the samples came from; if that input is constant there, its std
//                    over all pairs; if constant everywhere, 1
//   signal var_d   = unbiased sample variance of x_{t+1,d} over the samples when count >= 2;
//                    with one sample (or a variance <= noise floor) the variance of x_{t+1,d} over
//                    the source mode's pairs: one observation says nothing about how the reset
//                    varies, so its uncertainty is as broad as the mode the state comes from
//   noise var_d    = max(noise_fraction * signal var_d, 1e-12 * max(1, mean_d^2))
// Near a sample the map returns that sample's next state with a small variance; away from the
// samples it reverts to their mean with the full signal variance. With one sample the mean is that
// sample's x_{t+1} everywhere. A transition with count >= min_learned_samples is ResetFit::kLearned.
// The rule depends only on the count, so `hgp-train inspect` recovers it from the model file's
// transition counts with reset_fit_for_count and the threshold the trainer writes into provenance.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gp_builder.hpp"
#include "trial_csv.hpp"

namespace hgp {

// One pair (x_t, u_t) -> x_{t+1}: trial index (into the label list / TrialSet::trials, not the
// trial id), its step t (the pair uses rows t and t + 1), and row = the data row of step t when all
// trials are concatenated in order (the CSV row minus the header).
struct StepRef {
  int32_t trial = 0;
  int32_t t = 0;
  int32_t row = 0;
};

enum class ResetFit : int32_t {
  kLearned = 0,  // hyperparameters by maximum marginal likelihood (the GP trainer)
  kFixed = 1,    // too few samples: data-derived fixed hyperparameters (see above)
};

struct TransitionTableOptions {
  int32_t min_learned_samples = 5;  // fewer samples -> ResetFit::kFixed
  double fixed_noise_fraction = 1e-2;  // kFixed noise variance relative to the signal variance
};

struct TransitionEntry {
  int32_t from = 0;
  int32_t to = 0;
  int32_t count = 0;               // == samples.size()
  std::vector<StepRef> samples;    // (count) in data order
  ResetFit fit = ResetFit::kLearned;
};

struct TransitionTable {
  int32_t n_modes = 0;
  int32_t n_trials = 0;
  int32_t n_pairs = 0;                           // sum over trials of (steps - 1)
  std::vector<int32_t> mode_steps;               // (n_modes) steps with z_t = i, last steps too
  std::vector<std::vector<StepRef>> self_pairs;  // (n_modes) pairs with z_t = z_{t+1} = i
  std::vector<TransitionEntry> transitions;      // T, ascending (from, to)
  std::vector<int32_t> transition_index;         // (n_modes x n_modes) row-major, [from * n + to]:
                                                 //   index into transitions, or -1
  std::vector<StepRef> pairs;                    // (n_pairs) every pair in data order: guard inputs
  std::vector<int32_t> next_mode;                // (n_pairs) z_{t+1} of pairs[k]: guard labels
  std::vector<int32_t> initial_mode_count;       // (n_modes) trials with z_0 = i
  std::vector<double> initial_mode_prob;         // (n_modes) initial_mode_count / n_trials

  // Index into transitions of (from, to), or -1 if it is not in T (or out of range).
  int32_t find(int32_t from, int32_t to) const;
};

// Builds the table from labels[trial][t] (one label per step of each trial, temporally ordered).
// n_modes <= 0 infers max label + 1. Returns false with a one-line reason for no trials, an empty
// trial, or a label outside [0, n_modes). A trial of one step has no pairs but counts for p(z_0).
bool build_transition_table(const std::vector<std::vector<int32_t>>& labels, int32_t n_modes,
                            const TransitionTableOptions& options, TransitionTable* table,
                            std::string* error);

// The rule for a transition seen `count` times.
ResetFit reset_fit_for_count(int32_t count, const TransitionTableOptions& options);
const char* reset_fit_name(ResetFit fit);  // "learned" / "fixed"

// The fixed hyperparameters of transition `index` (whatever its fit; used for kFixed), with the
// inputs and targets from `data` (trials in the order of the labels). out->hyper has one entry per
// output (n_x), all with the same lengthscales. False with a reason on mismatched data.
struct FixedResetHyper {
  std::vector<double> output_mean;  // (n_x)
  std::vector<GpHyper> hyper;       // (n_x)
};
bool fixed_reset_hyperparameters(const TransitionTable& table, int32_t index, const TrialSet& data,
                                 const TransitionTableOptions& options, FixedResetHyper* out,
                                 std::string* error);

// Gathers the pairs' inputs [x_t; u_t] into *inputs ((n_x + n_u) x n, column-major: one column a
// pair, the layout of GuardData and GpBuildInput::inputs) and, if next_state is not null, x_{t+1}
// into *next_state (n x n_x, column-major: the layout of GpBuildInput::targets); n = pairs.size().
void gather_pairs(const TrialSet& data, const std::vector<StepRef>& pairs,
                  std::vector<double>* inputs, std::vector<double>* next_state);

// One line per mode and per transition, for the CLI.
std::string describe_transition_table(const TransitionTable& table);

}  // namespace hgp
