// The sliding-mass simulator: dynamics, trials, datasets and their files.
#include "sliding_mass.hpp"

#include <cmath>
#include <filesystem>
#include <system_error>

#include "sim_random.hpp"

namespace hgp {

const char* phase_name(SlidingMassPhase phase) {
  switch (phase) {
    case SlidingMassPhase::kFree: return "free";
    case SlidingMassPhase::kStuck: return "stuck";
    case SlidingMassPhase::kSlipping: return "slipping";
    case SlidingMassPhase::kResting: return "resting";
  }
  return "unknown";
}

// ---- Dynamics ---------------------------------------------------------------------------

namespace {

// Beyond the sticky point: Coulomb friction, force held constant over the step. The step is
// integrated exactly in pieces: up to the instant the velocity reaches zero, then at rest (or
// breaking away again when the pull exceeds the resting friction).
SlidingMassState coulomb_step(const SlidingMassParams& p, const SlidingMassState& s, double u) {
  double position = s.position, velocity = s.velocity, remaining = p.dt;
  for (int piece = 0; piece < 3 && remaining > 0.0; ++piece) {
    if (velocity == 0.0) {
      if (std::fabs(u) <= p.rest_friction_force) break;  // held at rest
      // Breaks away in the direction of the pull; friction cannot reverse it.
      const double a = (u - std::copysign(p.kinetic_friction_force, u)) / p.mass;
      position += 0.5 * a * remaining * remaining;
      velocity = a * remaining;
      break;
    }
    const double a = (u - std::copysign(p.kinetic_friction_force, velocity)) / p.mass;
    if (a * velocity < 0.0) {
      const double time_to_rest = -velocity / a;
      if (time_to_rest < remaining) {
        position += velocity * time_to_rest + 0.5 * a * time_to_rest * time_to_rest;
        velocity = 0.0;
        remaining -= time_to_rest;
        continue;
      }
    }
    position += velocity * remaining + 0.5 * a * remaining * remaining;
    velocity += a * remaining;
    remaining = 0.0;
  }
  SlidingMassState next{position, velocity, SlidingMassPhase::kSlipping};
  if (position < p.sticky_position)
    next.phase = SlidingMassPhase::kFree;  // pushed back onto the frictionless side
  else if (velocity == 0.0)
    next.phase = SlidingMassPhase::kResting;
  return next;
}

}  // namespace

SlidingMassState sliding_mass_step(const SlidingMassParams& p, const SlidingMassState& s,
                                   double u) {
  switch (s.phase) {
    case SlidingMassPhase::kStuck:
      // Static friction holds up to static_friction_force; above it the block slips with an
      // instant jump of the velocity (no displacement within the step).
      if (u > p.static_friction_force)
        return {p.sticky_position, p.slip_velocity, SlidingMassPhase::kSlipping};
      return {p.sticky_position, 0.0, SlidingMassPhase::kStuck};
    case SlidingMassPhase::kFree: {
      const double a = u / p.mass;
      const double position = s.position + s.velocity * p.dt + 0.5 * a * p.dt * p.dt;
      // Reaching the sticky point halts the block at once.
      if (position >= p.sticky_position)
        return {p.sticky_position, 0.0, SlidingMassPhase::kStuck};
      return {position, s.velocity + a * p.dt, SlidingMassPhase::kFree};
    }
    case SlidingMassPhase::kSlipping:
    case SlidingMassPhase::kResting:
      return coulomb_step(p, s, u);
  }
  return s;
}

// ---- Randomness -------------------------------------------------------------------------

namespace {

std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t set, std::uint64_t redraw,
                          std::uint64_t trial) {
  return sim_mix(sim_mix(sim_mix(sim_mix(seed) ^ set) ^ redraw) ^ trial);
}

// The policy as the scenario states it: K = [-stiffness, -damping], k = stiffness * target.
Eigen::RowVector2d policy_gain(const SlidingMassParams& p) {
  return Eigen::RowVector2d(-p.stiffness, -p.damping);
}
double policy_offset(const SlidingMassParams& p) { return p.stiffness * p.target_position; }

}  // namespace

// ---- Trials and sets --------------------------------------------------------------------

namespace {

// One trial with `action(t, measured x_t, rng)` as the controller: x_0 ~ p(x_0), then per row
// the measurement noise and the action's draws, in that order.
template <class Action>
SlidingMassTrial run_trial(const SlidingMassParams& p, std::mt19937_64& rng, const Action& action) {
  const int rows = p.horizon + 1;
  SlidingMassTrial trial;
  trial.X.resize(rows, 2);
  trial.U.resize(rows, 1);
  trial.X_true.resize(rows, 2);
  trial.phase.resize(rows);

  SlidingMassState state;
  state.position = p.x0_position_mean + p.x0_position_std * standard_normal(rng);
  state.velocity = p.x0_velocity_mean + p.x0_velocity_std * standard_normal(rng);
  state.phase = state.position < p.sticky_position
                    ? SlidingMassPhase::kFree
                    : (state.velocity == 0.0 ? SlidingMassPhase::kResting
                                             : SlidingMassPhase::kSlipping);
  for (int t = 0; t < rows; ++t) {
    trial.X_true.row(t) << state.position, state.velocity;
    trial.phase[t] = state.phase;
    for (int i = 0; i < 2; ++i)
      trial.X(t, i) = trial.X_true(t, i) + p.measurement_noise_std * standard_normal(rng);
    // The controller sees the measured state.
    const double u = action(t, Eigen::Vector2d(trial.X.row(t).transpose()), rng);
    trial.U(t, 0) = u;
    if (t + 1 == rows) break;
    const SlidingMassState next = sliding_mass_step(p, state, u);
    if (next.phase == SlidingMassPhase::kStuck && state.phase != SlidingMassPhase::kStuck &&
        trial.halt_step < 0)
      trial.halt_step = t + 1;
    if (state.phase == SlidingMassPhase::kStuck && next.phase == SlidingMassPhase::kSlipping &&
        trial.slip_step < 0)
      trial.slip_step = t + 1;
    state = next;
  }
  return trial;
}

}  // namespace

SlidingMassTrial simulate_sliding_mass_trial(const SlidingMassParams& p, std::mt19937_64& rng) {
  const Eigen::RowVector2d K = policy_gain(p);
  const double k = policy_offset(p);
  return run_trial(p, rng, [&](int, const Eigen::Vector2d& x, std::mt19937_64& r) {
    return K.dot(x) + k + p.action_noise_std * standard_normal(r);
  });
}

SlidingMassSet simulate_sliding_mass_policy(const SlidingMassParams& p, const LinearPolicy& policy,
                                            int trials, std::uint64_t seed, int* clipped) {
  SlidingMassSet set;
  for (int i = 0; i < trials; ++i) {
    std::mt19937_64 rng(stream_seed(seed, kPolicyStream, 0, static_cast<std::uint64_t>(i)));
    set.trials.push_back(run_trial(p, rng, [&](int t, const Eigen::Vector2d& x, std::mt19937_64& r) {
      return policy.act(t, x, r, clipped)[0];
    }));
  }
  return set;
}

int SlidingMassSet::slips() const {
  int count = 0;
  for (const auto& trial : trials) count += trial.slipped() ? 1 : 0;
  return count;
}

namespace {

// Trials first..first+count-1 of one stream family and redraw.
void append_trials(const SlidingMassParams& p, std::uint64_t seed, std::uint64_t stream,
                   int redraw, int first, int count, SlidingMassSet* set) {
  for (int i = first; i < first + count; ++i) {
    std::mt19937_64 rng(stream_seed(seed, stream, static_cast<std::uint64_t>(redraw),
                                    static_cast<std::uint64_t>(i)));
    set->trials.push_back(simulate_sliding_mass_trial(p, rng));
  }
}

// The first `count` trials of a stream family, redrawn until they show both outcomes.
SlidingMassSet draw_mixed_set(const SlidingMassParams& p, std::uint64_t seed,
                              std::uint64_t stream, int count) {
  SlidingMassSet set;
  for (int redraw = 0;; ++redraw) {
    set.trials.clear();
    set.redraws = redraw;
    append_trials(p, seed, stream, redraw, 0, count, &set);
    const int slips = set.slips();
    if ((slips > 0 && slips < count) || redraw >= p.max_set_redraws) break;
  }
  return set;
}

}  // namespace

SlidingMassData generate_sliding_mass_data(const SlidingMassParams& p, std::uint64_t seed) {
  SlidingMassData data;
  data.d15_train = draw_mixed_set(p, seed, kTrainStream, p.d15_train_trials);
  // D40 continues D15's streams: the same first trials plus the rest.
  data.d40_train = data.d15_train;
  append_trials(p, seed, kTrainStream, data.d15_train.redraws, p.d15_train_trials,
                p.d40_train_trials - p.d15_train_trials, &data.d40_train);
  data.test = draw_mixed_set(p, seed, kTestStream, p.test_trials);
  data.scenario = sliding_mass_scenario(p);
  return data;
}

Scenario sliding_mass_scenario(const SlidingMassParams& p) {
  const double noise_var = p.measurement_noise_std * p.measurement_noise_std;
  Eigen::Vector2d x0_mean(p.x0_position_mean, p.x0_velocity_mean);
  // The recorded x_0 is the true x_0 plus measurement noise: that is the distribution stated.
  Eigen::Matrix2d x0_cov = Eigen::Vector2d(p.x0_position_std * p.x0_position_std + noise_var,
                                           p.x0_velocity_std * p.x0_velocity_std + noise_var)
                               .asDiagonal();
  Eigen::MatrixXd K = policy_gain(p);
  Eigen::VectorXd k = Eigen::VectorXd::Constant(1, policy_offset(p));
  Eigen::MatrixXd S = Eigen::MatrixXd::Constant(1, 1, p.action_noise_std * p.action_noise_std);
  return make_time_invariant_scenario(x0_mean, x0_cov, p.horizon, p.dt, K, k, S);
}

TrialSet to_trial_set(const SlidingMassSet& set) {
  TrialSet out;
  out.n_x = 2;
  out.n_u = 1;
  out.n_f = 0;
  for (int i = 0; i < set.size(); ++i) {
    Trial trial;
    trial.id = i;
    trial.X = set.trials[i].X;
    trial.U = set.trials[i].U;
    trial.F.resize(trial.X.rows(), 0);
    out.trials.push_back(std::move(trial));
  }
  return out;
}

bool write_sliding_mass_data(const SlidingMassData& data, const std::string& dir,
                             std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    if (error) *error = dir + ": cannot create directory: " + ec.message();
    return false;
  }
  const std::filesystem::path base(dir);
  const std::pair<const char*, const SlidingMassSet*> files[] = {
      {"D15_train.csv", &data.d15_train},
      {"D15_test.csv", &data.test},
      {"D40_train.csv", &data.d40_train},
      {"D40_test.csv", &data.test}};
  for (const auto& [name, set] : files)
    if (!write_trial_csv((base / name).string(), to_trial_set(*set), error)) return false;
  return write_scenario((base / "scenario.json").string(), data.scenario, error);
}

}  // namespace hgp
