// Every physical, policy and dataset parameter of the sliding-mass experiment, in one place.
//
// What the paper says (Khader et al., RA-L 2020, Sec. V-A and Fig. 4a): a 1-D block is pulled
// by a stochastic linear Gaussian regulator towards a target beyond a point of high static
// friction. It moves freely, without friction, until it reaches that "sticky" point, where it is
// halted (its velocity drops to zero at once). It then either stays stuck or slips: an instant
// jump of the velocity to 5 m/s, followed by motion under kinetic friction. T = 75, dt = 0.05 s;
// D15 = 15 training + 5 test trials, D40 = 40 + 5. The paper gives no other numbers.
//
// What we chose (everything below), and why:
//   * State x = [position; velocity] (n_x = 2), action u = force (n_u = 1), mass 1 kg, so the
//     numbers read as forces and accelerations alike.
//   * Policy: a PD regulator towards target_position, u = -stiffness (p - target) - damping v
//     + e, e ~ N(0, action_noise_std^2); as the scenario's linear Gaussian policy
//     K = [-stiffness, -damping], k = stiffness * target, S = action_noise_std^2. It acts on the
//     recorded (measured) state, so every CSV row satisfies u = K x + k + e exactly.
//   * Free region p < sticky_position: frictionless, exact integration of the constant force
//     over a step (zero-order hold). A step that would cross sticky_position instead ends at
//     [sticky_position, 0]: the halt.
//   * Stuck at the sticky point: static friction holds while the applied force u <=
//     static_friction_force; a step with u > static_friction_force ends at [sticky_position,
//     slip_velocity]: the slip, an instant jump with no displacement. The decision is a
//     deterministic function of (x, u), so a guard on (x, u) can learn it; it is stochastic
//     through the policy noise e. While stuck the mean pull is stiffness * (target -
//     sticky_position) = 2 N, and static_friction_force sits 2.3 noise standard deviations
//     above it, a slip hazard of about 1.1 % per stuck step. The block is halted near step 17,
//     so over the ~58 stuck steps of a trial about 45 % of the trials slip (47 % of 1600
//     trials over seeds 1-40), at times spread over the whole stuck phase.
//   * Beyond the sticky point: Coulomb friction. Moving, kinetic_friction_force opposes the
//     velocity (with the controller's pull and damping, about -7 m/s^2: from 5 m/s to rest in
//     ~0.75 s, near 2.78 m); at rest, rest_friction_force holds it against any |u| below it
//     (the pull there is about -1.5 N), so a block that slipped comes to rest again and stays.
//   * Measurement noise N(0, measurement_noise_std^2) on each recorded state component (the
//     2e-3 of docs/DESIGN.md section 4); the dynamics evolve the true state.
//
// Modes Algorithm 1 should find: free motion (accelerating towards the sticky point), stuck
// (position = sticky_position, velocity ~ 0), slipping (position > sticky_position, velocity
// from 5 m/s down to 0) and resting after the slip (velocity ~ 0 near the target). Transitions:
// free -> stuck (the halt), stuck -> slipping (the jump), slipping -> resting.
#pragma once

#include <cstdint>

namespace hgp {

struct SlidingMassParams {
  // ---- Time ----
  double dt = 0.05;   // s per step
  int horizon = 75;   // steps; a trial has horizon + 1 rows (states x_0 .. x_horizon)

  // ---- Body and surface ----
  double mass = 1.0;                    // kg
  double sticky_position = 1.0;         // m, the point of high static friction x_s
  double static_friction_force = 3.15;  // N, largest pull the sticky point holds
  double slip_velocity = 5.0;           // m/s, velocity right after a slip (the paper's 5 m/s)
  double kinetic_friction_force = 4.0;  // N, opposes motion beyond the sticky point
  double rest_friction_force = 6.0;     // N, static friction beyond the sticky point (>= kinetic)

  // ---- Policy: u = -stiffness (p - target_position) - damping v + e ----
  double target_position = 2.0;  // m, beyond the sticky point
  double stiffness = 2.0;        // N/m
  double damping = 1.0;          // N s/m
  double action_noise_std = 0.5; // N, standard deviation of e

  // ---- Initial state p(x_0) (true state; the scenario adds the measurement noise) ----
  double x0_position_mean = 0.0;  // m
  double x0_position_std = 0.05;  // m
  double x0_velocity_mean = 0.0;  // m/s
  double x0_velocity_std = 0.05;  // m/s

  // ---- Measurement ----
  double measurement_noise_std = 2e-3;  // m and m/s, on every recorded state component

  // ---- Datasets (D40_train starts with the D15_train trials; both share one test set) ----
  int d15_train_trials = 15;
  int d40_train_trials = 40;
  int test_trials = 5;
  // A training or test set whose trials all stick or all slip is drawn again from fresh random
  // streams (at most this many times), so every set shows both outcomes.
  int max_set_redraws = 100;
};

}  // namespace hgp
