// The MuJoCo arm experiment: the model loads cleanly, the data are deterministic, every trial
// shows both contacts as velocity jumps found from the data alone, the scenario's linear
// policy reproduces the recorded torques, and the files parse back.
#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "arm_sim.hpp"
#include "temp_dir.hpp"

using hgp::ArmParams;
using hgp::ArmTrial;

namespace {

// One model and one full dataset (seed 1) shared by the tests that only read them.
const hgp::ArmModel& shared_model() {
  static hgp::ArmModel model = [] {
    hgp::ArmModel m;
    std::string error;
    if (!hgp::load_arm_model(hgp::default_arm_model_path(), &m, &error)) FAIL(error);
    return m;
  }();
  return model;
}

const hgp::ArmData& shared_data() {
  static hgp::ArmData data = [] {
    hgp::ArmData d;
    std::string error;
    if (!hgp::generate_arm_data(shared_model(), ArmParams(), 1, &d, &error)) FAIL(error);
    return d;
  }();
  return data;
}

int g_mujoco_warnings = 0;
void count_warning(const char*) { ++g_mujoco_warnings; }

// A contact as a user would find it in the CSV: the tip's velocity towards a surface (from
// the features f3..f5) drops from approach speed to about zero at once and stays there. "At
// once" is one row, or two when the contact begins in the last milliseconds of a step and the
// impact's few-millisecond transient straddles a sample. The drop is compared with the
// step-to-step changes of the same velocity during the free motion just before it.
struct DetectedJump {
  int row = -1;          // first row at rest against the surface; -1 if none
  int rows = 0;          // rows the drop took (1 or 2)
  double jump = 0.0;     // m/s, velocity drop over those rows
  double before = 0.0;   // m/s, towards the surface before the drop
  double after = 0.0;    // m/s, at `row`
  double ratio = 0.0;    // jump / rms of the free-motion step-to-step changes
};

constexpr double kStoppedSpeed = 0.015;  // m/s: |velocity| of a peg held by a surface
constexpr double kMovingSpeed = 0.03;    // m/s: approach speed (the reference moves at 0.06)
constexpr int kFreeWindow = 10;          // rows of free motion the drop is compared with

// component: 1 = Y (the plate's edge), 2 = Z (the platform); sign: the direction of motion
// into the surface (-1 for Z, +1 for Y). Searches rows >= first.
DetectedJump detect_contact(const Eigen::MatrixXd& F, int component, double sign, int first) {
  const int rows = static_cast<int>(F.rows());
  auto velocity = [&](int t) { return sign * F(t, 3 + component); };  // towards the surface
  DetectedJump found;
  for (int t = std::max(first, 2); t < rows && found.row < 0; ++t) {
    if (std::fabs(velocity(t)) >= kStoppedSpeed) continue;
    const double drop1 = velocity(t - 1) - velocity(t);
    const double drop2 = velocity(t - 2) - velocity(t);
    // Two rows when the row before already took a fifth of the drop (a contact late in a step).
    if (velocity(t - 2) > kMovingSpeed && drop2 - drop1 > 0.2 * drop2) {
      found.row = t;
      found.rows = 2;
    } else if (velocity(t - 1) > kMovingSpeed) {
      found.row = t;
      found.rows = 1;
    }
  }
  if (found.row < 0) return found;
  const int start = found.row - found.rows;  // last row still moving freely
  found.before = velocity(start);
  found.after = velocity(found.row);
  found.jump = found.before - found.after;
  double sum_squares = 0.0;
  int count = 0;
  for (int t = std::max(1, start - kFreeWindow); t <= start; ++t, ++count)
    sum_squares += std::pow(velocity(t) - velocity(t - 1), 2);
  found.ratio = count > 0 ? found.jump / std::sqrt(sum_squares / count) : 0.0;
  return found;
}

}  // namespace

TEST_CASE("the arm model loads in MuJoCo 2.2 and a rollout raises no warning", "[sim][arm]") {
  CHECK(mj_version() == mjVERSION_HEADER);
  // Any warning MuJoCo prints goes through mju_user_warning: count them (restored at the end).
  void (*previous)(const char*) = mju_user_warning;
  mju_user_warning = count_warning;
  g_mujoco_warnings = 0;

  hgp::ArmModel model;
  std::string error;
  REQUIRE(hgp::load_arm_model(hgp::default_arm_model_path(), &model, &error));  // empty buffer
  CHECK(model.m->nq == 7);
  CHECK(model.m->nu == 7);
  CHECK(model.m->opt.timestep == 0.001);
  const ArmParams p;
  hgp::ArmPlan plan;
  REQUIRE(hgp::make_arm_plan(model, p, &plan, &error));
  CHECK(plan.max_ik_error < 1e-6);  // sub-micron; the null-space pull leaves a small residual
  hgp::ArmDataPtr d = hgp::make_arm_data(model);
  std::mt19937_64 rng(7);
  const ArmTrial trial = hgp::simulate_arm_trial(model, p, plan, 1.0, rng, d.get());
  CHECK(trial.warnings == 0);
  CHECK(trial.warning_text.empty());
  CHECK(hgp::arm_warning_count(d.get()) == 0);
  CHECK(trial.clipped_controls == 0);
  CHECK(trial.max_penetration < 1e-3);  // firm contact: well under a millimetre
  CHECK(g_mujoco_warnings == 0);
  mju_user_warning = previous;
}

TEST_CASE("a bad model path is a one-line error", "[sim][arm]") {
  hgp::ArmModel model;
  std::string error;
  CHECK_FALSE(hgp::load_arm_model("/nonexistent/arm.xml", &model, &error));
  CHECK(error.find("/nonexistent/arm.xml") == 0);
  CHECK(error.find('\n') == std::string::npos);
  CHECK(model.m == nullptr);
}

TEST_CASE("the datasets have the experiment's sizes and gain scales", "[sim][arm]") {
  const hgp::ArmData& d = shared_data();
  const ArmParams p;
  REQUIRE(d.d15_train.size() == 15);
  REQUIRE(d.d40_train.size() == 40);
  REQUIRE(d.test.size() == 5);
  for (int i = 0; i < 15; ++i) {
    CHECK(d.d40_train[i].X == d.d15_train[i].X);  // D40 starts with D15
    CHECK(d.d15_train[i].gain_scale == 1.0);
  }
  const double scales[] = {1.02, 0.98, 1.05, 0.95, 1.10};
  for (int i = 15; i < 40; ++i) CHECK(d.d40_train[i].gain_scale == scales[(i - 15) / 5]);
  for (const ArmTrial& t : d.test) CHECK(t.gain_scale == 0.90);
  for (const auto* set : {&d.d40_train, &d.test})
    for (const ArmTrial& t : *set) {
      CHECK(t.X.rows() == 101);
      CHECK(t.X.cols() == 14);
      CHECK(t.U.cols() == 7);
      CHECK(t.F.cols() == 18);
      CHECK(t.warnings == 0);
      CHECK(t.clipped_controls == 0);
    }
  // Keep it fast: 45 trials of 5 s each (the budget is generous for a loaded machine).
  CHECK(d.sim_seconds < 30.0);
}

TEST_CASE("the same seed writes the same data, another seed other data", "[sim][arm]") {
  const hgp::ArmData& a = shared_data();
  hgp::ArmData b, c;
  std::string error;
  REQUIRE(hgp::generate_arm_data(shared_model(), ArmParams(), 1, &b, &error));
  REQUIRE(hgp::generate_arm_data(shared_model(), ArmParams(), 2, &c, &error));
  for (size_t i = 0; i < a.d40_train.size(); ++i) {
    CHECK(a.d40_train[i].X == b.d40_train[i].X);  // bit for bit
    CHECK(a.d40_train[i].U == b.d40_train[i].U);
    CHECK(a.d40_train[i].F == b.d40_train[i].F);
  }
  for (size_t i = 0; i < a.test.size(); ++i) CHECK(a.test[i].U == b.test[i].U);
  CHECK(a.scenario.k == b.scenario.k);
  CHECK(a.scenario.S == b.scenario.S);
  CHECK(a.d15_train[0].X != c.d15_train[0].X);
  CHECK(a.test[0].U != c.test[0].U);
}

TEST_CASE("every trial shows both contacts as jumps of the end-effector velocity",
          "[sim][arm]") {
  const hgp::ArmData& d = shared_data();
  const std::pair<const char*, const std::vector<ArmTrial>*> sets[] = {
      {"D40_train (D15 first)", &d.d40_train}, {"test", &d.test}};
  int two_row_drops = 0;
  std::vector<double> ratios;
  for (const auto& [name, trials] : sets)
    for (size_t i = 0; i < trials->size(); ++i) {
      const ArmTrial& trial = (*trials)[i];
      INFO(name << " trial " << i);
      // The platform: the tip's downward velocity drops to ~0.
      const DetectedJump platform = detect_contact(trial.F, 2, -1.0, 1);
      INFO("platform: row " << platform.row << " (" << platform.rows << " rows) jump "
                            << platform.jump << " m/s, ratio " << platform.ratio
                            << ", MuJoCo's first contact row " << trial.platform_contact_step);
      REQUIRE(platform.row > 0);
      CHECK(platform.row <= 100);
      CHECK(platform.jump > 0.04);
      CHECK(platform.ratio > 8.0);  // far above the free-motion changes
      CHECK(std::abs(platform.row - trial.platform_contact_step) <= 1);
      // The plate's edge, later: the tip's +Y velocity drops to ~0.
      const DetectedJump edge = detect_contact(trial.F, 1, 1.0, platform.row + 1);
      INFO("edge: row " << edge.row << " (" << edge.rows << " rows) jump " << edge.jump
                        << " m/s, ratio " << edge.ratio << ", MuJoCo's first contact row "
                        << trial.edge_contact_step);
      REQUIRE(edge.row > platform.row);
      CHECK(edge.row <= 100);
      CHECK(edge.jump > 0.03);
      CHECK(edge.ratio > 4.0);  // the sliding is jittery (the reference noise), the impact more so
      CHECK(std::abs(edge.row - trial.edge_contact_step) <= 1);
      two_row_drops += (platform.rows == 2) + (edge.rows == 2);
      ratios.push_back(edge.ratio);
      // After it the peg stays against the edge: Y stays put for the rest of the trial.
      const double y_at_contact = trial.F(edge.row, 1);
      for (int t = edge.row; t < trial.F.rows(); ++t) CHECK(std::fabs(trial.F(t, 1) - y_at_contact) < 0.003);
      // And stays on the platform: the tip's height stays within 1 mm of the surface.
      for (int t = platform.row; t < trial.F.rows(); ++t) CHECK(std::fabs(trial.F(t, 2)) < 1e-3);
    }
  // Most impacts fall well inside a step; a few straddle a sample.
  CHECK(two_row_drops <= 10);
  std::sort(ratios.begin(), ratios.end());
  WARN("edge jump / free-motion rms: min " << ratios.front() << ", median "
                                          << ratios[ratios.size() / 2] << "; drops over two rows: "
                                          << two_row_drops << " of " << 2 * ratios.size());
}

TEST_CASE("the scenario's linear policy reproduces the recorded torques of the test trials",
          "[sim][arm]") {
  const hgp::ArmData& d = shared_data();
  const hgp::Scenario& s = d.scenario;
  const ArmParams p;
  std::string error;
  REQUIRE(hgp::validate_scenario(s, &error));
  CHECK(s.n_x == 14);
  CHECK(s.n_u == 7);
  CHECK(s.horizon == 100);
  CHECK(s.dt == 0.05);
  CHECK(s.policy_steps == 101);

  // Residual r_t = u_t - (K_t x_t + k_t) is the noise term: Kp G_t n_t to first order.
  double residual_squares = 0.0, linearisation_squares = 0.0, mahalanobis = 0.0;
  int count = 0;
  const hgp::ArmVector kp = hgp::arm_kp(p, p.test_gain_scale);
  for (const ArmTrial& trial : d.test)
    for (int t = 0; t <= p.horizon; ++t, ++count) {
      const Eigen::VectorXd x = trial.X.row(t).transpose();
      const Eigen::VectorXd r = trial.U.row(t).transpose() - (s.gain(t) * x + s.offset(t));
      const Eigen::VectorXd first_order =
          kp.asDiagonal() * d.plan.noise_gain[t] * trial.reference_noise.row(t).transpose();
      residual_squares += r.squaredNorm();
      linearisation_squares += (r - first_order).squaredNorm();
      const Eigen::MatrixXd S = s.noise_cov(t);
      mahalanobis += r.dot(S.llt().solve(r));
    }
  const double residual_rms = std::sqrt(residual_squares / count);
  const double linearisation_rms = std::sqrt(linearisation_squares / count);
  INFO("rms |u - (K x + k)| " << residual_rms << " N m, rms after removing Kp G n "
                              << linearisation_rms << " N m, mean Mahalanobis^2 "
                              << mahalanobis / count);
  CHECK(residual_rms > 0.1);                       // the noise is there ...
  CHECK(linearisation_rms < 0.1 * residual_rms);   // ... and is what S_t describes
  // e_t ~ N(0, S_t) makes the mean of r' S^-1 r at most n_u = 7 (rank 2 + the floor).
  CHECK(mahalanobis / count > 1.0);
  CHECK(mahalanobis / count < 7.0);

  // Without reference noise the recorded torque is exactly the policy's mean.
  ArmParams quiet = p;
  quiet.reference_noise_variance = 0.0;
  hgp::ArmDataPtr data = hgp::make_arm_data(shared_model());
  std::mt19937_64 rng(3);
  const ArmTrial trial =
      hgp::simulate_arm_trial(shared_model(), quiet, d.plan, p.test_gain_scale, rng, data.get());
  double worst = 0.0;
  for (int t = 0; t <= p.horizon; ++t) {
    const Eigen::VectorXd x = trial.X.row(t).transpose();
    const Eigen::VectorXd mean = s.gain(t) * x + s.offset(t);
    worst = std::max(worst, (trial.U.row(t).transpose() - mean).cwiseAbs().maxCoeff());
  }
  CHECK(worst < 1e-9);

  // p(x_0) covers the test trials' initial states.
  for (const ArmTrial& t : d.test)
    for (int i = 0; i < 14; ++i)
      CHECK(std::fabs(t.X(0, i) - s.x0_mean[i]) < 5.0 * std::sqrt(s.x0_cov[i * 14 + i]));
}

TEST_CASE("the arm's files parse back to the same data", "[sim][arm]") {
  const hgp::ArmData& d = shared_data();
  const hgp_test::TempDir dir("hgp_test_arm");
  std::string error;
  REQUIRE(hgp::write_arm_data(d, (dir / "out").string(), &error));
  const std::pair<const char*, const std::vector<ArmTrial>*> files[] = {
      {"D15_train.csv", &d.d15_train},
      {"D15_test.csv", &d.test},
      {"D40_train.csv", &d.d40_train},
      {"D40_test.csv", &d.test}};
  for (const auto& [name, trials] : files) {
    INFO(name);
    hgp::TrialSet read;
    REQUIRE(hgp::read_trial_csv((dir / "out" / name).string(), &read, &error));
    CHECK(read.n_x == 14);
    CHECK(read.n_u == 7);
    CHECK(read.n_f == 18);
    REQUIRE(read.trials.size() == trials->size());
    for (size_t i = 0; i < trials->size(); ++i) {
      CHECK(read.trials[i].steps() == 101);
      CHECK(read.trials[i].X == (*trials)[i].X);  // bit for bit
      CHECK(read.trials[i].U == (*trials)[i].U);
      CHECK(read.trials[i].F == (*trials)[i].F);
    }
  }
  hgp::Scenario scenario;
  REQUIRE(hgp::read_scenario((dir / "out" / "scenario.json").string(), &scenario, &error));
  CHECK(scenario.K == d.scenario.K);
  CHECK(scenario.k == d.scenario.k);
  CHECK(scenario.S == d.scenario.S);
  CHECK(scenario.u_min == d.scenario.u_min);
  CHECK(scenario.u_max == d.scenario.u_max);
  CHECK(scenario.x0_mean == d.scenario.x0_mean);
  // The training controller's scenario: the same p(x_0) and D gains, P gains and offsets of
  // gain scale 1 instead of the test's.
  hgp::Scenario train;
  REQUIRE(hgp::read_scenario((dir / "out" / "train_scenario.json").string(), &train, &error));
  CHECK(train.K == d.train_scenario.K);
  CHECK(train.x0_mean == scenario.x0_mean);
  CHECK(train.x0_cov == scenario.x0_cov);
  const double s = hgp::ArmParams().test_gain_scale;
  const size_t position_gain = 0, velocity_gain = 7;  // K_0's (0, 0) and (0, 7) entries
  CHECK(train.K[position_gain] == Approx(scenario.K[position_gain] / s));
  CHECK(train.K[velocity_gain] == scenario.K[velocity_gain]);
  CHECK(train.k[5] == Approx(scenario.k[5] / s));
}
