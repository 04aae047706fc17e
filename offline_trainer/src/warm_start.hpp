// warm_start.hpp - a refit that starts from the previous model (hgp-train fit --warm-start OLD),
// for the model-based RL loop in which the data grow by a few trials per iteration.
//
// What is taken from the old model file, and where it goes:
//   1. Modes. The file holds no DPGMM components, but its guard is what the fit learnt of the
//      modes: row t+1 of every new trial gets the old guard's label at (x_t, u_t), row 0 that of
//      row 1. These labels are the DPGMM's initial responsibilities (one initialisation instead
//      of n_init k-means ones); the DPGMM then runs to convergence as usual, so it may merge,
//      split or drop modes (kmax is the new fit's).
//   2. Matching. Each new mode is matched to the old mode most of its rows started from (ties:
//      the lower old mode); a new mode whose rows mostly started elsewhere may still match the
//      same old mode as another (a split). Transition a -> b matches old (match a -> match b)
//      when that old transition exists and match a != match b.
//   3. GPs. A matched mode GP (reset map) starts from the old one's hyperparameters alone (one
//      start instead of three) and, sparse with the same inducing count, from its inducing
//      inputs instead of k-means (gp_trainer.hpp, GpWarmStart). Unmatched GPs train cold.
//   4. Guard. The grid search is the old (log2 C, log2 gamma) with one step either way (3 x 3),
//      still growing at the border and refined at half step (guard_trainer.hpp). The old C and
//      gamma are read from the provenance hgp-train fit records ("guard C .. gamma ..").
// Nothing else carries over: the transition table, the fixed-hyperparameter rules and the
// export are the cold fit's.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "gp_trainer.hpp"
#include "guard_trainer.hpp"
#include "trial_csv.hpp"

namespace hgp {

struct WarmStart {
  std::string path;
  int n_x = 0, n_u = 0, n_modes = 0;
  std::vector<GpWarmStart> mode_gp;                  // (old n_modes)
  std::vector<std::pair<int, int>> transition;       // (old n_transitions) from, to
  std::vector<GpWarmStart> reset_gp;                 // (old n_transitions)
  double guard_c = 0, guard_gamma = 0;               // 0: not recorded (cold grid)
  std::vector<int> row_labels;                       // step 1's labels of the data
};

// Reads the old model and labels `data`'s rows with its guard (step 1; trials stacked in
// order, as clustering_input's rows). False with a one-line *error (unreadable, not a model,
// dimensions that differ from the data's).
bool load_warm_start(const std::string& path, const TrialSet& data, WarmStart* warm, std::string* error);

// Step 2: for every new mode 0..n_new-1 the matched old mode (-1: none), from the initial
// (old) and final (new) labels of the same rows.
std::vector<int> match_modes(const std::vector<int>& old_labels, const std::vector<int>& new_labels,
                             int n_old, int n_new);

// Step 4: the 3 x 3 grid around the old C and gamma (unchanged options if not recorded).
void centre_guard_grid(const WarmStart& warm, GuardTrainOptions* options);

}  // namespace hgp
