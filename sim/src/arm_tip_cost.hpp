// The arm's planning cost: the peg tip's error along the reference, stated over the state the
// runtime predicts (joint positions and velocities), for hgp-plan --cost.
//
// The runtime's quadratic cost is (x_t - x*_t)' Q (x_t - x*_t) with per-step targets. The tip
// error is a function of the joint angles, so it is expressed to first order around the
// reference: x*_t = [q_ref,t, 0] (the nominal IK reference of the scenario's controller, the
// q_ref,t of its offsets k_t = s Kp q_ref,t) and Q = 1e4 Jbar' Jbar on the joint block (Jbar
// the mean over t of the tip's 3 x 7 position Jacobian at q_ref,t; velocities unweighted), so
// that (q - q_ref,t)' Q (q - q_ref,t) ~ |tip(q) - tip_ref,t|^2 in cm^2. The runtime takes one
// weight matrix for all steps, so Jbar stands for each step's J_t: over a test-controller
// trial the sum is within 10 % of the true squared tip error (tests/sim/test_policy_run.cpp),
// in free motion alone ~27 % above it. Where a contact holds the peg back from the
// reference (which presses 2 cm into the surfaces) the error is that of the reference, as
// the task states it.
//
//   tip_cost.json: {"kind": "quadratic", "x_target": [[..14..] x (horizon+1)], "x_weight": [[..] x 14]}
//   reference.csv: t,tip_x,tip_y,tip_z,q_ref0..q_ref6  (the nominal tip path and its IK, per step)
#pragma once

#include <string>

#include "arm_controller.hpp"
#include "arm_model.hpp"
#include "arm_params.hpp"

namespace hgp {

// Writes tip_cost.json and reference.csv into dir (which exists). False with a one-line *error.
bool write_arm_tip_cost(const ArmModel& model, const ArmParams& params, const ArmPlan& plan, const std::string& dir,
                        std::string* error);

}  // namespace hgp
