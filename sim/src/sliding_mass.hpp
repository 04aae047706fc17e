// The sliding-mass simulator and its datasets (the paper's first experiment). The physics and
// every parameter are documented in sliding_mass_params.hpp.
//
//   SlidingMassData data = generate_sliding_mass_data(SlidingMassParams(), seed);
//   write_sliding_mass_data(data, "out/", &error);   // D15_*, D40_* CSVs and scenario.json
//
// Randomness: each trial draws from its own std::mt19937_64 seeded from (seed, set, redraw,
// trial index), and normal variates come from our own Box-Muller on its raw output, so the data
// are bit-identical across standard libraries and do not depend on how many trials are drawn.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "linear_policy.hpp"
#include "scenario.hpp"
#include "sliding_mass_params.hpp"
#include "trial_csv.hpp"

namespace hgp {

// The regime the block is in at a time step (ground truth for checking a clustering).
enum class SlidingMassPhase : int {
  kFree = 0,      // before the sticky point, frictionless
  kStuck = 1,     // halted at the sticky point, held by static friction
  kSlipping = 2,  // beyond the sticky point, moving under kinetic friction
  kResting = 3,   // beyond the sticky point, at rest after a slip
};
const char* phase_name(SlidingMassPhase phase);

// The true (noiseless) state of the block.
struct SlidingMassState {
  double position = 0.0;  // m
  double velocity = 0.0;  // m/s
  SlidingMassPhase phase = SlidingMassPhase::kFree;
};

// One step of the dynamics: the state dt later when force u (N) is held over the step.
SlidingMassState sliding_mass_step(const SlidingMassParams& params, const SlidingMassState& state,
                                   double force);

// One simulated trial, horizon + 1 rows.
struct SlidingMassTrial {
  Eigen::MatrixXd X;       // (horizon+1 x 2) recorded states [position, velocity]: true + noise
  Eigen::MatrixXd U;       // (horizon+1 x 1) force applied at each step (row horizon: the policy's
                           //   action at the last state, applied to no transition)
  Eigen::MatrixXd X_true;  // (horizon+1 x 2) noiseless states
  std::vector<SlidingMassPhase> phase;  // (horizon+1) phase of each row
  int halt_step = -1;  // first row at the sticky point (velocity 0), -1 if never reached
  int slip_step = -1;  // row right after the slip (velocity = slip_velocity), -1 if none

  bool slipped() const { return slip_step >= 0; }
};

// Simulates one trial: x_0 ~ p(x_0), then the policy and the dynamics for horizon steps.
SlidingMassTrial simulate_sliding_mass_trial(const SlidingMassParams& params,
                                             std::mt19937_64& rng);

struct SlidingMassSet {
  std::vector<SlidingMassTrial> trials;
  int redraws = 0;  // times the set was drawn again because all its trials had one outcome

  int slips() const;
  int size() const { return static_cast<int>(trials.size()); }
};

// The four datasets of the experiment and the scenario that generated them.
struct SlidingMassData {
  SlidingMassSet d15_train;  // params.d15_train_trials trials
  SlidingMassSet d40_train;  // params.d40_train_trials trials; the first d15_train_trials are d15_train's
  SlidingMassSet test;       // params.test_trials trials, written as D15_test.csv and D40_test.csv
  Scenario scenario;         // p(x_0) of the recorded x_0, the policy, horizon and dt
};

// Trials of a given policy (hgp-sim sliding-mass --policy): trial i from its own stream of
// (seed, i), x_0 ~ p(x_0) and measurement noise as in the datasets, the policy acting on the
// measured state; *clipped counts the actions its bounds clipped.
SlidingMassSet simulate_sliding_mass_policy(const SlidingMassParams& params, const LinearPolicy& policy,
                                            int trials, std::uint64_t seed, int* clipped);

SlidingMassData generate_sliding_mass_data(const SlidingMassParams& params, std::uint64_t seed);

// The scenario of the experiment: x0_mean, x0_cov = diag(x0 std^2 + measurement noise^2),
// the PD policy as a time-invariant K, k, S, horizon and dt.
Scenario sliding_mass_scenario(const SlidingMassParams& params);

// The CSV form of a set: trial ids 0, 1, 2, ...; columns trial,t,x0,x1,u0.
TrialSet to_trial_set(const SlidingMassSet& set);

// Writes D15_train.csv, D15_test.csv, D40_train.csv, D40_test.csv and scenario.json into dir
// (created if missing). False with a one-line *error on failure.
bool write_sliding_mass_data(const SlidingMassData& data, const std::string& dir,
                             std::string* error);

}  // namespace hgp
