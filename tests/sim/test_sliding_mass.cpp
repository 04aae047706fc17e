// The sliding-mass simulator: the physics of each regime, determinism, both outcomes in every
// set, agreement with the scenario, and the files it writes.
#include <catch2/catch.hpp>

#include <random>
#include <string>

#include "sliding_mass.hpp"
#include "temp_dir.hpp"

using hgp::SlidingMassParams;
using hgp::SlidingMassPhase;
using hgp::SlidingMassState;

namespace {

bool same_data(const hgp::SlidingMassSet& a, const hgp::SlidingMassSet& b) {
  if (a.size() != b.size()) return false;
  for (int i = 0; i < a.size(); ++i)
    if (a.trials[i].X != b.trials[i].X || a.trials[i].U != b.trials[i].U) return false;
  return true;
}

// Every set of a dataset.
std::vector<const hgp::SlidingMassSet*> all_sets(const hgp::SlidingMassData& d) {
  return {&d.d15_train, &d.d40_train, &d.test};
}

}  // namespace

TEST_CASE("free motion integrates the held force exactly", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const SlidingMassState s{0.2, 0.5, SlidingMassPhase::kFree};
  const SlidingMassState next = hgp::sliding_mass_step(p, s, 2.0);
  CHECK(next.phase == SlidingMassPhase::kFree);
  CHECK(next.position == Approx(0.2 + 0.5 * p.dt + 0.5 * 2.0 * p.dt * p.dt));
  CHECK(next.velocity == Approx(0.5 + 2.0 * p.dt));
}

TEST_CASE("reaching the sticky point halts the block at once", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const SlidingMassState s{p.sticky_position - 0.05, 2.0, SlidingMassPhase::kFree};
  const SlidingMassState next = hgp::sliding_mass_step(p, s, 1.0);
  CHECK(next.phase == SlidingMassPhase::kStuck);
  CHECK(next.position == p.sticky_position);
  CHECK(next.velocity == 0.0);
}

TEST_CASE("static friction holds up to the threshold, then the block jumps to 5 m/s",
          "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const SlidingMassState stuck{p.sticky_position, 0.0, SlidingMassPhase::kStuck};
  const SlidingMassState held = hgp::sliding_mass_step(p, stuck, p.static_friction_force);
  CHECK(held.phase == SlidingMassPhase::kStuck);
  CHECK(held.velocity == 0.0);
  CHECK(held.position == p.sticky_position);
  const SlidingMassState slip =
      hgp::sliding_mass_step(p, stuck, std::nextafter(p.static_friction_force, 10.0));
  CHECK(slip.phase == SlidingMassPhase::kSlipping);
  CHECK(slip.velocity == p.slip_velocity);
  CHECK(p.slip_velocity == 5.0);
  CHECK(slip.position == p.sticky_position);
}

TEST_CASE("kinetic friction decelerates a slip to rest, and rest friction holds it",
          "[sim][sliding_mass]") {
  const SlidingMassParams p;
  SlidingMassState s{p.sticky_position, p.slip_velocity, SlidingMassPhase::kSlipping};
  // With no pull, the deceleration is exactly kinetic friction / mass.
  const SlidingMassState one = hgp::sliding_mass_step(p, s, 0.0);
  CHECK(one.velocity == Approx(p.slip_velocity - p.kinetic_friction_force / p.mass * p.dt));
  int steps = 0;
  while (s.phase == SlidingMassPhase::kSlipping && steps < 1000) {
    const SlidingMassState next = hgp::sliding_mass_step(p, s, 0.0);
    CHECK(next.velocity <= s.velocity);
    CHECK(next.velocity >= 0.0);  // friction stops the block, never reverses it
    s = next;
    ++steps;
  }
  REQUIRE(s.phase == SlidingMassPhase::kResting);
  CHECK(s.velocity == 0.0);
  const double stop_distance =
      p.slip_velocity * p.slip_velocity / (2.0 * p.kinetic_friction_force / p.mass);
  CHECK(s.position == Approx(p.sticky_position + stop_distance));
  // A pull below the resting friction does not move it; one above does.
  const SlidingMassState held = hgp::sliding_mass_step(p, s, -0.9 * p.rest_friction_force);
  CHECK(held.phase == SlidingMassPhase::kResting);
  CHECK(held.position == s.position);
  const SlidingMassState moved = hgp::sliding_mass_step(p, s, 1.1 * p.rest_friction_force);
  CHECK(moved.phase == SlidingMassPhase::kSlipping);
  CHECK(moved.velocity > 0.0);
}

TEST_CASE("the same seed gives identical data, another seed different data",
          "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const hgp::SlidingMassData a = hgp::generate_sliding_mass_data(p, 7);
  const hgp::SlidingMassData b = hgp::generate_sliding_mass_data(p, 7);
  const hgp::SlidingMassData c = hgp::generate_sliding_mass_data(p, 8);
  CHECK(same_data(a.d15_train, b.d15_train));
  CHECK(same_data(a.d40_train, b.d40_train));
  CHECK(same_data(a.test, b.test));
  CHECK_FALSE(same_data(a.d15_train, c.d15_train));
  CHECK_FALSE(same_data(a.test, c.test));
}

TEST_CASE("set sizes, rows per trial, and D40 extends D15", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const hgp::SlidingMassData d = hgp::generate_sliding_mass_data(p, 1);
  CHECK(d.d15_train.size() == 15);
  CHECK(d.d40_train.size() == 40);
  CHECK(d.test.size() == 5);
  for (const auto* set : all_sets(d))
    for (const auto& trial : set->trials) {
      CHECK(trial.X.rows() == 76);
      CHECK(trial.X.cols() == 2);
      CHECK(trial.U.rows() == 76);
      CHECK(trial.U.cols() == 1);
      CHECK(trial.phase.size() == 76u);
      CHECK(trial.X.allFinite());
      CHECK(trial.U.allFinite());
    }
  for (int i = 0; i < 15; ++i) CHECK(d.d40_train.trials[i].X == d.d15_train.trials[i].X);
}

TEST_CASE("both outcomes occur in every set, slips in 30-60 % overall", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  int slips = 0, trials = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const hgp::SlidingMassData d = hgp::generate_sliding_mass_data(p, seed);
    for (const auto* set : all_sets(d)) {
      INFO("seed " << seed << ", set of " << set->size());
      CHECK(set->slips() > 0);
      CHECK(set->slips() < set->size());
    }
    slips += d.d40_train.slips();
    trials += d.d40_train.size();
  }
  const double fraction = static_cast<double>(slips) / trials;
  CHECK(fraction > 0.3);
  CHECK(fraction < 0.6);
}

TEST_CASE("every trial is halted at the sticky point, and slips jump at once",
          "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const hgp::SlidingMassData d = hgp::generate_sliding_mass_data(p, 3);
  for (const auto& trial : d.d40_train.trials) {
    REQUIRE(trial.halt_step > 0);
    const int h = trial.halt_step;
    // Moving freely right before, velocity 0 right after halting.
    CHECK(trial.phase[h - 1] == SlidingMassPhase::kFree);
    CHECK(trial.X_true(h - 1, 1) > 0.5);
    CHECK(trial.phase[h] == SlidingMassPhase::kStuck);
    CHECK(trial.X_true(h, 0) == p.sticky_position);
    CHECK(trial.X_true(h, 1) == 0.0);
    CHECK(std::fabs(trial.X(h, 1)) < 6 * p.measurement_noise_std);  // recorded: noise only
    const int last_stuck = trial.slipped() ? trial.slip_step - 1 : trial.X.rows() - 1;
    for (int t = h; t <= last_stuck; ++t) {
      CHECK(trial.phase[t] == SlidingMassPhase::kStuck);
      CHECK(trial.X_true(t, 1) == 0.0);
    }
    // The outcome is decided by the applied force alone: a guard on (x, u) can learn it.
    for (int t = h; t < last_stuck; ++t) CHECK(trial.U(t, 0) <= p.static_friction_force);
    if (!trial.slipped()) continue;
    const int s = trial.slip_step;
    CHECK(trial.U(s - 1, 0) > p.static_friction_force);
    CHECK(trial.X_true(s - 1, 1) == 0.0);
    CHECK(trial.X_true(s, 1) == 5.0);  // the whole jump within one step
    CHECK(trial.X_true(s, 0) == p.sticky_position);
    CHECK(trial.phase[s] == SlidingMassPhase::kSlipping);
    // Then decelerating, never speeding up, possibly to rest.
    for (int t = s; t + 1 < trial.X.rows(); ++t) {
      CHECK(trial.X_true(t + 1, 1) <= trial.X_true(t, 1));
      CHECK(trial.X_true(t + 1, 1) >= 0.0);
      CHECK(trial.phase[t + 1] != SlidingMassPhase::kStuck);
    }
  }
}

TEST_CASE("the recorded actions follow the scenario's policy", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const hgp::SlidingMassData d = hgp::generate_sliding_mass_data(p, 2);
  const hgp::Scenario& s = d.scenario;
  std::string error;
  REQUIRE(hgp::validate_scenario(s, &error));
  CHECK(s.horizon == 75);
  CHECK(s.dt == 0.05);
  CHECK(s.policy_steps == 1);
  // e = u - K x - k over all training rows: mean 0, variance S.
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (const auto& trial : d.d40_train.trials)
    for (int t = 0; t < trial.X.rows(); ++t) {
      const double e = trial.U(t, 0) - (s.gain(t) * trial.X.row(t).transpose())(0) - s.offset(t)(0);
      sum += e;
      sum_sq += e * e;
      ++n;
    }
  const double mean = sum / n, var = sum_sq / n - mean * mean;
  CHECK(std::fabs(mean) < 0.05);
  CHECK(var == Approx(s.noise_cov(0)(0, 0)).epsilon(0.1));
  // p(x_0): the recorded first rows scatter around x0_mean.
  for (const auto& trial : d.d40_train.trials)
    for (int i = 0; i < 2; ++i)
      CHECK(std::fabs(trial.X(0, i) - s.x0_mean[i]) < 5 * std::sqrt(s.x0_cov[i * 3]));
}

TEST_CASE("the written files parse back to the same data", "[sim][sliding_mass]") {
  const SlidingMassParams p;
  const hgp::SlidingMassData d = hgp::generate_sliding_mass_data(p, 5);
  const hgp_test::TempDir dir("hgp_test_sliding_mass");
  std::string error;
  REQUIRE(hgp::write_sliding_mass_data(d, (dir / "out").string(), &error));

  const std::pair<const char*, const hgp::SlidingMassSet*> files[] = {
      {"D15_train.csv", &d.d15_train},
      {"D15_test.csv", &d.test},
      {"D40_train.csv", &d.d40_train},
      {"D40_test.csv", &d.test}};
  for (const auto& [name, set] : files) {
    INFO(name);
    hgp::TrialSet read;
    REQUIRE(hgp::read_trial_csv((dir / "out" / name).string(), &read, &error));
    CHECK(read.n_x == 2);
    CHECK(read.n_u == 1);
    CHECK(read.n_f == 0);
    REQUIRE(static_cast<int>(read.trials.size()) == set->size());
    for (int i = 0; i < set->size(); ++i) {
      CHECK(read.trials[i].id == i);
      CHECK(read.trials[i].steps() == 76);
      CHECK(read.trials[i].X == set->trials[i].X);  // bit for bit
      CHECK(read.trials[i].U == set->trials[i].U);
    }
  }
  hgp::Scenario scenario;
  REQUIRE(hgp::read_scenario((dir / "out" / "scenario.json").string(), &scenario, &error));
  CHECK(scenario.x0_mean == d.scenario.x0_mean);
  CHECK(scenario.x0_cov == d.scenario.x0_cov);
  CHECK(scenario.K == d.scenario.K);
  CHECK(scenario.k == d.scenario.k);
  CHECK(scenario.S == d.scenario.S);
  CHECK(scenario.horizon == 75);
  CHECK(scenario.dt == 0.05);
}
