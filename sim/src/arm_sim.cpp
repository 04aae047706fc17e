// The arm experiment's trials, datasets, scenario and files.
#include "arm_sim.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "sim_random.hpp"

namespace hgp {

namespace {

// Each trial's stream: (seed, set, trial index) mixed (sim_random.hpp).
std::uint64_t arm_stream_seed(std::uint64_t seed, std::uint64_t set, std::uint64_t trial) {
  return sim_mix(sim_mix(sim_mix(seed) ^ set) ^ trial);
}

// Physics substeps per recorded step; 0 when dt is not a whole number of model timesteps.
int substeps_per_step(const mjModel* m, double dt) {
  const double ratio = dt / m->opt.timestep;
  const long rounded = std::lround(ratio);
  return (rounded >= 1 && std::fabs(ratio - rounded) < 1e-9 * ratio) ? static_cast<int>(rounded) : 0;
}

// Row t of the CSV from d's current (fresh mj_step1) kinematics: x and f.
void record_state(const ArmModel& model, const mjData* d, int t, ArmTrial* trial) {
  for (int i = 0; i < kArmDof; ++i) {
    trial->X(t, i) = d->qpos[i];
    trial->X(t, kArmDof + i) = d->qvel[i];
  }
  const Eigen::Map<const Eigen::Matrix<double, kArmDof, 1>> qvel(d->qvel);
  Eigen::Matrix<double, 3, kArmDof, Eigen::RowMajor> jacp;
  for (int k = 0; k < kArmFeaturePoints; ++k) {
    const int site = model.feature_sites[k];
    mj_jacSite(model.m, d, jacp.data(), nullptr, site);
    trial->F.block<1, 3>(t, 6 * k) = Eigen::Map<const Eigen::RowVector3d>(d->site_xpos + 3 * site);
    trial->F.block<1, 3>(t, 6 * k + 3) = (jacp * qvel).transpose();
  }
}

// Contact bookkeeping after the collision stage: first touches and deepest penetration.
void note_contacts(const ArmModel& model, const mjData* d, ArmTrial* trial) {
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int other = c.geom1 == model.peg_geom ? c.geom2 : (c.geom2 == model.peg_geom ? c.geom1 : -1);
    if (other < 0) continue;
    trial->max_penetration = std::max(trial->max_penetration, -c.dist);
    if (other == model.platform_geom && trial->platform_contact_time < 0.0)
      trial->platform_contact_time = d->time;
    if (other == model.plate_geom && trial->edge_contact_time < 0.0)
      trial->edge_contact_time = d->time;
  }
}

int first_row_at_or_after(double time, double dt) {
  return time < 0.0 ? -1 : static_cast<int>(std::ceil(time / dt - 1e-9));
}

}  // namespace

namespace {

// One trial with `action(t, &trial)` as the controller (it reads trial->X.row(t)): x_0 drawn
// around the home posture, then per row the action's draws; u held over the step.
template <class Action>
ArmTrial run_arm_trial(const ArmModel& model, const ArmParams& p, const ArmPlan& plan, std::mt19937_64& rng,
                   mjData* d, const Action& action) {
  const mjModel* m = model.m;
  const int rows = p.horizon + 1;
  const int substeps = substeps_per_step(m, p.dt);
  ArmTrial trial;
  trial.X.resize(rows, kArmStateDim);
  trial.U.resize(rows, kArmDof);
  trial.F.resize(rows, kArmFeatureDim);
  trial.reference_noise = Eigen::MatrixXd::Zero(rows, 2);
  trial.q_reference = Eigen::MatrixXd::Zero(rows, kArmDof);

  mj_resetData(m, d);
  for (int i = 0; i < kArmDof; ++i) d->qpos[i] = plan.q_home[i] + p.initial_q_std * standard_normal(rng);
  for (int i = 0; i < kArmDof; ++i) d->qvel[i] = p.initial_qdot_std * standard_normal(rng);

  ArmVector u = ArmVector::Zero();
  for (int t = 0; t < rows; ++t) {
    // Position and velocity stages (kinematics, contacts, qfrc_bias) at the state of row t.
    mj_step1(m, d);
    note_contacts(model, d, &trial);
    record_state(model, d, t, &trial);
    u = action(t, &trial);
    trial.U.row(t) = u.transpose();
    for (int i = 0; i < kArmDof; ++i)
      if (u[i] < m->actuator_ctrlrange[2 * i] || u[i] > m->actuator_ctrlrange[2 * i + 1])
        ++trial.clipped_controls;
    if (t + 1 == rows) break;
    // Zero-order hold of u over the step; gravity and Coriolis compensated by the environment.
    for (int s = 0; s < substeps; ++s) {
      if (s > 0) {
        mj_step1(m, d);
        note_contacts(model, d, &trial);
      }
      for (int i = 0; i < kArmDof; ++i) {
        d->ctrl[i] = u[i];
        d->qfrc_applied[i] = d->qfrc_bias[i];
      }
      mj_step2(m, d);
    }
  }
  trial.platform_contact_step = first_row_at_or_after(trial.platform_contact_time, p.dt);
  trial.edge_contact_step = first_row_at_or_after(trial.edge_contact_time, p.dt);
  trial.warnings = arm_warning_count(d);
  trial.warning_text = arm_warning_summary(d);
  return trial;
}

}  // namespace

ArmTrial simulate_arm_trial(const ArmModel& model, const ArmParams& p, const ArmPlan& plan,
                            double gain_scale, std::mt19937_64& rng, mjData* d) {
  ArmController controller(model, p, plan, gain_scale);
  const double noise_std = std::sqrt(p.reference_noise_variance);
  ArmTrial trial = run_arm_trial(model, p, plan, rng, d, [&](int t, ArmTrial* trial) {
    const Eigen::Vector2d noise(noise_std * standard_normal(rng), noise_std * standard_normal(rng));
    trial->reference_noise.row(t) = noise.transpose();
    trial->q_reference.row(t) = controller.update_reference(t, noise).transpose();
    return controller.torque(trial->X.row(t).head<kArmDof>().transpose(),
                             trial->X.row(t).tail<kArmDof>().transpose());
  });
  trial.gain_scale = gain_scale;
  return trial;
}

namespace {

bool check_trial(const ArmTrial& trial, const char* set, int index, std::string* error) {
  const std::string name = std::string(set) + " trial " + std::to_string(index);
  if (trial.warnings > 0) {
    *error = name + ": MuJoCo warnings: " + trial.warning_text;
    return false;
  }
  if (trial.clipped_controls > 0) {
    *error = name + ": " + std::to_string(trial.clipped_controls) +
             " torques beyond the actuators' ctrlrange (the recorded u would not be applied)";
    return false;
  }
  if (!trial.X.allFinite() || !trial.U.allFinite() || !trial.F.allFinite()) {
    *error = name + ": non-finite values";
    return false;
  }
  return true;
}

}  // namespace

bool generate_arm_data(const ArmModel& model, const ArmParams& p, std::uint64_t seed,
                       ArmData* out, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (substeps_per_step(model.m, p.dt) == 0) {
    *error = "dt " + std::to_string(p.dt) + " s is not a whole number of model timesteps (" +
             std::to_string(model.m->opt.timestep) + " s)";
    return false;
  }
  ArmData data;
  if (!make_arm_plan(model, p, &data.plan, error)) return false;
  ArmDataPtr d = make_arm_data(model);

  auto run = [&](std::uint64_t stream, int index, double scale, const char* set,
                 std::vector<ArmTrial>* trials) {
    std::mt19937_64 rng(arm_stream_seed(seed, stream, static_cast<std::uint64_t>(index)));
    trials->push_back(simulate_arm_trial(model, p, data.plan, scale, rng, d.get()));
    return check_trial(trials->back(), set, index, error);
  };
  for (int i = 0; i < p.d15_train_trials; ++i)
    if (!run(kTrainStream, i, 1.0, "D15_train", &data.d15_train)) return false;
  // D40 continues D15's stream: the same first trials, then 5 per gain scale.
  data.d40_train = data.d15_train;
  int index = p.d15_train_trials;
  for (double scale : p.d40_gain_scales)
    for (int i = 0; i < p.d40_trials_per_scale; ++i, ++index)
      if (!run(kTrainStream, index, scale, "D40_train", &data.d40_train)) return false;
  for (int i = 0; i < p.test_trials; ++i)
    if (!run(kTestStream, i, p.test_gain_scale, "test", &data.test)) return false;

  data.scenario = arm_scenario(model, p, data.plan);
  data.train_scenario = arm_scenario(model, p, data.plan, 1.0);
  if (!validate_scenario(data.scenario, error) || !validate_scenario(data.train_scenario, error)) {
    *error = "scenario: " + *error;
    return false;
  }
  data.sim_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  *out = std::move(data);
  return true;
}

bool simulate_arm_policy(const ArmModel& model, const ArmParams& p, const LinearPolicy& policy, int trials,
                         std::uint64_t seed, std::vector<ArmTrial>* out, int* clipped, std::string* error) {
  if (substeps_per_step(model.m, p.dt) == 0) {
    *error = "dt " + std::to_string(p.dt) + " s is not a whole number of model timesteps";
    return false;
  }
  ArmPlan plan;
  if (!make_arm_plan(model, p, &plan, error)) return false;
  ArmDataPtr d = make_arm_data(model);
  out->clear();
  for (int i = 0; i < trials; ++i) {
    std::mt19937_64 rng(arm_stream_seed(seed, kPolicyStream, static_cast<std::uint64_t>(i)));
    out->push_back(run_arm_trial(model, p, plan, rng, d.get(), [&](int t, ArmTrial* trial) {
      return ArmVector(policy.act(t, trial->X.row(t).transpose(), rng, clipped));
    }));
    // A torque beyond the actuators' range (a policy without the scenario's u_min / u_max)
    // would be clamped by MuJoCo and recorded unclamped: refused by check_trial.
    if (!check_trial(out->back(), "policy", i, error)) return false;
  }
  return true;
}

Scenario arm_scenario(const ArmModel& model, const ArmParams& p, const ArmPlan& plan, double gain_scale) {
  const int steps = p.horizon + 1;
  const ArmVector kp = arm_kp(p, gain_scale < 0 ? p.test_gain_scale : gain_scale);
  const ArmVector kd = arm_kd(p);

  Scenario s;
  s.n_x = kArmStateDim;
  s.n_u = kArmDof;
  s.horizon = p.horizon;
  s.dt = p.dt;
  s.x0_mean.assign(kArmStateDim, 0.0);
  for (int i = 0; i < kArmDof; ++i) s.x0_mean[i] = plan.q_home[i];
  s.x0_cov.assign(kArmStateDim * kArmStateDim, 0.0);
  for (int i = 0; i < kArmStateDim; ++i) {
    const double std_dev = i < kArmDof ? p.initial_q_std : p.initial_qdot_std;
    s.x0_cov[i * kArmStateDim + i] = std_dev * std_dev + p.x0_cov_floor;
  }

  s.policy_steps = steps;
  s.K.assign(static_cast<size_t>(steps) * kArmDof * kArmStateDim, 0.0);
  s.k.assign(static_cast<size_t>(steps) * kArmDof, 0.0);
  s.S.assign(static_cast<size_t>(steps) * kArmDof * kArmDof, 0.0);
  for (int t = 0; t < steps; ++t) {
    double* K = s.K.data() + static_cast<size_t>(t) * kArmDof * kArmStateDim;
    double* k = s.k.data() + static_cast<size_t>(t) * kArmDof;
    for (int i = 0; i < kArmDof; ++i) {
      K[i * kArmStateDim + i] = -kp[i];
      K[i * kArmStateDim + kArmDof + i] = -kd[i];
      k[i] = kp[i] * plan.q_reference(t, i);
    }
    // Cov(Kp G n) with n ~ N(0, var I_2), plus the floor.
    const Eigen::Matrix<double, kArmDof, 2> B = kp.asDiagonal() * plan.noise_gain[t];
    Eigen::Matrix<double, kArmDof, kArmDof> S = p.reference_noise_variance * B * B.transpose();
    S = 0.5 * (S + S.transpose()).eval();
    S.diagonal().array() += p.action_cov_floor;
    Eigen::Map<Eigen::Matrix<double, kArmDof, kArmDof, Eigen::RowMajor>>(
        s.S.data() + static_cast<size_t>(t) * kArmDof * kArmDof) = S;
  }
  s.u_min.resize(kArmDof);
  s.u_max.resize(kArmDof);
  for (int i = 0; i < kArmDof; ++i) {
    s.u_min[i] = model.m->actuator_ctrlrange[2 * i];
    s.u_max[i] = model.m->actuator_ctrlrange[2 * i + 1];
  }
  return s;
}

TrialSet arm_trial_set(const std::vector<ArmTrial>& trials) {
  TrialSet out;
  out.n_x = kArmStateDim;
  out.n_u = kArmDof;
  out.n_f = kArmFeatureDim;
  for (size_t i = 0; i < trials.size(); ++i) {
    Trial trial;
    trial.id = static_cast<std::int64_t>(i);
    trial.X = trials[i].X;
    trial.U = trials[i].U;
    trial.F = trials[i].F;
    out.trials.push_back(std::move(trial));
  }
  return out;
}

bool write_arm_data(const ArmData& data, const std::string& dir, std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    *error = dir + ": cannot create directory: " + ec.message();
    return false;
  }
  const std::filesystem::path base(dir);
  const std::pair<const char*, const std::vector<ArmTrial>*> files[] = {
      {"D15_train.csv", &data.d15_train},
      {"D15_test.csv", &data.test},
      {"D40_train.csv", &data.d40_train},
      {"D40_test.csv", &data.test}};
  for (const auto& [name, trials] : files)
    if (!write_trial_csv((base / name).string(), arm_trial_set(*trials), error)) return false;
  return write_scenario((base / "scenario.json").string(), data.scenario, error) &&
         write_scenario((base / "train_scenario.json").string(), data.train_scenario, error);
}

}  // namespace hgp
