// cost_model.hpp - how long a rollout will take, from timed rollouts on the model at
// start-up: time = fixed + horizon x components x (per_step + per_sample x mc_samples),
// per_step measured for each propagation (hgp_propagation: the UT with the GP variance over
// the sigma points, or at the centre point only, the cheaper one hgpd degrades to, and the
// linearised one, one GP evaluation per component). Work per step is linear in the components
// alive and in the guard samples (each sample is one SVM evaluation over the support
// vectors); the GP and UT part does not depend on the samples. Calibration runs with one
// component so the per-component cost is exact; cost_tracker.hpp corrects it while serving.
#pragma once

#include <atomic>
#include <string>

#include "hgp/hgp.h"

namespace hgpd {

struct CostModel {
  double fixed_s = 0;              // per rollout, independent of the horizon
  double per_step_s = 0;           // per step and component, without guard samples
  double per_step_centre_s = 0;    //   the same with the GP variance at the centre point only
  double per_step_linearised_s = 0;//   the same with the linearised propagation
  double per_sample_s = 0;         // per step, component and guard sample
  double publish_fixed_s = 2e-4;   // encoding and publishing a reply: fixed part
  double publish_per_byte_s = 2e-9;//   and per byte
  int calibration_rollouts = 0;
  double calibration_seconds = 0;  // wall time the calibration took

  // components: alive per step on average (need not be whole); propagation: hgp_propagation.
  double rollout_s(int horizon, double components, int mc_samples,
                   int32_t propagation = HGP_PROPAGATE_UNSCENTED) const {
    return work_s(double(horizon) * components, mc_samples, propagation);
  }
  // The same for a rollout that ran `segment_steps` components summed over its steps.
  double work_s(double segment_steps, int mc_samples, int32_t propagation) const {
    return fixed_s + segment_steps * (step_s(propagation) + per_sample_s * mc_samples);
  }
  // Per step and component without guard samples; an uncalibrated price is the UT's.
  double step_s(int32_t propagation) const {
    const double price = propagation == HGP_PROPAGATE_CENTRE_VARIANCE ? per_step_centre_s
                         : propagation == HGP_PROPAGATE_LINEARISED  ? per_step_linearised_s
                                                                    : per_step_s;
    return price > 0 ? price : per_step_s;
  }
  double publish_s(size_t bytes) const { return publish_fixed_s + publish_per_byte_s * double(bytes); }
};

// Longest a calibration may take: a model too slow for this is too slow to serve at the
// limits, and start-up or a reload must not hang on it.
constexpr double kCalibrationBudgetS = 10.0;

// Times rollouts (the fastest of 5 at each point) with the workspace and result given, which
// must be sized for max_horizon and mc_samples. False with *error if a rollout fails, the
// whole takes longer than budget_s, or *cancel (may be null) becomes true; a rollout in
// progress stops at the budget's end, cancel is seen between rollouts.
bool calibrate_cost_model(const hgp_model* model, hgp_workspace* workspace,
                          hgp_rollout_result* result, int max_horizon, int mc_samples,
                          const std::atomic<bool>* cancel, double budget_s, CostModel* cost,
                          std::string* error);

// One line for the log, e.g. "cost model: 12.0 us + 35.1 us/step + 0.21 us/sample/step ...".
std::string describe_cost_model(const CostModel& cost);

}  // namespace hgpd
