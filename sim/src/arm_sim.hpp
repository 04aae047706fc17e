// The 7-DOF arm experiment's trials and datasets (the paper's second experiment). The model is
// sim/models/arm_peg.xml, the controller arm_controller.hpp, every number arm_params.hpp.
//
//   ArmModel model;  load_arm_model(default_arm_model_path(), &model, &error);
//   ArmData data;    generate_arm_data(model, ArmParams(), seed, &data, &error);
//   write_arm_data(data, "out/", &error);   // D15_*, D40_* CSVs and scenario.json
//
// CSV columns (docs/DESIGN.md section 2): x = [q (7, rad), qdot (7, rad/s)], u = the PD torque
// (7, N m) held over the step, f = for each of the sites peg_tip, flange_x, flange_y (three
// non-collinear points on the end effector): position (3, m) then linear velocity (3, m/s), in
// world coordinates, so f0..f2 = tip position, f3..f5 = tip velocity, f6..f11 = flange_x,
// f12..f17 = flange_y. 101 rows per trial: x_0 .. x_100; row 100's u is the controller's action
// at the last state (applied to no transition).
//
// Randomness: each trial draws from its own std::mt19937_64 seeded from (seed, set, trial
// index) and normal variates come from our own Box-Muller on its raw output, so the files are
// bit-identical across standard libraries for a given seed and MuJoCo build.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "arm_controller.hpp"
#include "arm_model.hpp"
#include "arm_params.hpp"
#include "linear_policy.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {

// One simulated trial, horizon + 1 rows.
struct ArmTrial {
  double gain_scale = 1.0;          // on the P gains
  Eigen::MatrixXd X;                // (rows x 14) [q, qdot]
  Eigen::MatrixXd U;                // (rows x 7) PD torque from row t's state, held to row t+1
  Eigen::MatrixXd F;                // (rows x 18) features, layout above
  Eigen::MatrixXd reference_noise;  // (rows x 2) the X and Y noise drawn at each step, m
  Eigen::MatrixXd q_reference;      // (rows x 7) the IK's joint reference at each step

  // Ground truth of the contacts, from MuJoCo's contact list at every physics step.
  double platform_contact_time = -1.0;  // s, first peg-platform contact; -1 if none
  double edge_contact_time = -1.0;      // s, first peg-plate contact; -1 if none
  int platform_contact_step = -1;       // first row at or after it: the jump is between rows
  int edge_contact_step = -1;           //   step-1 and step; -1 if none
  double max_penetration = 0.0;         // m, deepest peg contact over the trial

  int clipped_controls = 0;  // torque entries beyond the actuator's ctrlrange (MuJoCo clamps)
  int warnings = 0;          // MuJoCo warnings raised during the trial (mjData.warning)
  std::string warning_text;  // which ones
};

// Simulates one trial at P-gain scale gain_scale into d (reset first). rng draws the initial
// state, then the X and Y reference noise of each step in order.
ArmTrial simulate_arm_trial(const ArmModel& model, const ArmParams& params, const ArmPlan& plan,
                            double gain_scale, std::mt19937_64& rng, mjData* d);

// The four datasets of the experiment and the scenario of its test controller.
struct ArmData {
  ArmPlan plan;
  std::vector<ArmTrial> d15_train;  // 15 trials, gain scale 1
  std::vector<ArmTrial> d40_train;  // d15_train, then 5 trials at each of d40_gain_scales
  std::vector<ArmTrial> test;       // 5 trials at test_gain_scale; D15_test.csv = D40_test.csv
  Scenario scenario;                // the test controller, linearised (arm_scenario)
  Scenario train_scenario;          // D15_train's controller (gain scale 1), for fit --select
  double sim_seconds = 0.0;         // wall time of all simulations
};

// Simulates every trial. False with a one-line *error when the plan fails, a trial raises a
// MuJoCo warning or clips a torque (the recorded u would not be the applied one).
bool generate_arm_data(const ArmModel& model, const ArmParams& params, std::uint64_t seed,
                       ArmData* out, std::string* error);

// Trials of a given policy (hgp-sim arm --policy): trial i from its own stream of (seed, i),
// x_0 as in the datasets, u_t = the policy's action at the recorded state, held over the step.
// *clipped counts the torques the policy's bounds clipped. False with a one-line *error when
// a trial raises a MuJoCo warning or a torque leaves the actuators' range (no bounds given).
bool simulate_arm_policy(const ArmModel& model, const ArmParams& params, const LinearPolicy& policy, int trials,
                         std::uint64_t seed, std::vector<ArmTrial>* out, int* clipped, std::string* error);

// The test controller in the contract's form u_t = K_t x_t + k_t + e_t, e_t ~ N(0, S_t), one
// entry per row t = 0..horizon:
//   K_t = [-s Kp, -Kd] (constant), k_t = s Kp q_ref,t with the nominal IK reference (plan),
//   S_t = s Kp G_t (var I_2) G_t^T s Kp + action_cov_floor I, the reference noise carried
//   through the IK's linearisation G_t (plan.noise_gain) to the torque (s = gain_scale, by
//   default test_gain_scale);
//   u_min / u_max = the actuators' ctrlrange;
//   p(x_0) = N([q_home, 0], diag(initial_q_std^2, initial_qdot_std^2) + x0_cov_floor I), the
//   distribution the trials' initial states are drawn from.
Scenario arm_scenario(const ArmModel& model, const ArmParams& params, const ArmPlan& plan,
                      double gain_scale = -1.0);

// The CSV form of a set: trial ids 0, 1, 2, ...; x, u and f columns.
TrialSet arm_trial_set(const std::vector<ArmTrial>& trials);

// Writes D15_train.csv, D15_test.csv, D40_train.csv, D40_test.csv, scenario.json and
// train_scenario.json into dir
// (created if missing). False with a one-line *error on failure.
bool write_arm_data(const ArmData& data, const std::string& dir, std::string* error);

}  // namespace hgp
