// hgp-sim --policy: a scenario file's policy run in the true simulators. The file must match
// the experiment; the recorded actions are the policy's, clipped to its bounds; two policies
// with one seed see the same initial states; the arm's linearised test controller run as a
// policy makes both contacts like the controller it states; and the arm's tip cost is the
// squared tip error to first order.
#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "arm_sim.hpp"
#include "arm_tip_cost.hpp"
#include "input_file.hpp"
#include "output_file.hpp"
#include "linear_policy.hpp"
#include "sliding_mass.hpp"
#include "temp_dir.hpp"

#include <nlohmann/json.hpp>

namespace {

// The arm's model and the datasets' plan, loaded as every arm test here needs them.
struct ArmSetup {
  ArmSetup() {
    std::string error;
    REQUIRE(hgp::load_arm_model(hgp::default_arm_model_path(), &model, &error));
    REQUIRE(hgp::make_arm_plan(model, params, &plan, &error));
  }
  hgp::ArmModel model;
  const hgp::ArmParams params;
  hgp::ArmPlan plan;
};

const hgp::PolicyShape kSlidingMass{"sliding mass", 2, 1, hgp::SlidingMassParams().horizon,
                                    hgp::SlidingMassParams().dt};

// The sliding mass's scenario with its policy replaced, written to `path`.
void write_sliding_policy(const std::string& path, double k0, double k1, double offset, double noise_var,
                          double u_min, double u_max) {
  hgp::Scenario s = hgp::sliding_mass_scenario(hgp::SlidingMassParams());
  s.K = {k0, k1};
  s.k = {offset};
  s.S = {noise_var};
  s.u_min = {u_min};
  s.u_max = {u_max};
  std::string error;
  REQUIRE(hgp::write_scenario(path, s, &error));
}

}  // namespace

TEST_CASE("a policy file that does not fit the experiment is refused with the reason", "[sim][policy]") {
  const hgp_test::TempDir dir("hgp_test_policy_fit");
  std::string error;
  hgp::LinearPolicy policy;
  hgp::Scenario s = hgp::sliding_mass_scenario(hgp::SlidingMassParams());
  REQUIRE(hgp::write_scenario((dir / "ok.json").string(), s, &error));
  CHECK(policy.load((dir / "ok.json").string(), kSlidingMass, &error));

  s.horizon = 50;
  REQUIRE(hgp::write_scenario((dir / "short.json").string(), s, &error));
  CHECK_FALSE(policy.load((dir / "short.json").string(), kSlidingMass, &error));
  CHECK(error.find("horizon 50, the sliding mass's is 75") != std::string::npos);

  s.horizon = 75;
  s.dt = 0.1;
  REQUIRE(hgp::write_scenario((dir / "dt.json").string(), s, &error));
  CHECK_FALSE(policy.load((dir / "dt.json").string(), kSlidingMass, &error));
  CHECK(error.find("dt") != std::string::npos);

  const hgp::PolicyShape arm{"arm", 14, 7, 75, 0.05};
  CHECK_FALSE(policy.load((dir / "ok.json").string(), arm, &error));
  CHECK(error.find("state dimension 2, the arm's is 14") != std::string::npos);

  REQUIRE(hgp::write_output_file((dir / "bad.json").string(), std::string("{\"K\": 1}"), &error));
  CHECK_FALSE(policy.load((dir / "bad.json").string(), kSlidingMass, &error));
  CHECK(error.find("bad.json") != std::string::npos);
  CHECK_FALSE(policy.load((dir / "missing.json").string(), kSlidingMass, &error));
}

TEST_CASE("the sliding mass records the policy's clipped actions on the measured state", "[sim][policy]") {
  const hgp_test::TempDir dir("hgp_test_policy_sm");
  const std::string path = (dir / "p.json").string();
  write_sliding_policy(path, -3.0, -1.5, 6.0, 0.0, -1.0, 4.0);  // noise-free, bounds that act
  hgp::LinearPolicy policy;
  std::string error;
  REQUIRE(policy.load(path, kSlidingMass, &error));
  int clipped = 0;
  const hgp::SlidingMassParams params;
  const hgp::SlidingMassSet set = hgp::simulate_sliding_mass_policy(params, policy, 20, 3, &clipped);
  REQUIRE(set.size() == 20);
  int counted = 0;
  for (const auto& trial : set.trials) {
    REQUIRE(trial.X.rows() == params.horizon + 1);
    for (int t = 0; t <= params.horizon; ++t) {
      const double raw = -3.0 * trial.X(t, 0) - 1.5 * trial.X(t, 1) + 6.0;
      CHECK(trial.U(t, 0) == std::clamp(raw, -1.0, 4.0));
      counted += raw < -1.0 || raw > 4.0;
    }
  }
  CHECK(clipped == counted);
  CHECK(clipped > 0);

  // The action noise has the policy's variance: u - (K x + k) over 30 trials x 76 rows.
  write_sliding_policy(path, -2.0, -1.0, 4.0, 0.25, -1e6, 1e6);
  REQUIRE(policy.load(path, kSlidingMass, &error));
  const hgp::SlidingMassSet noisy = hgp::simulate_sliding_mass_policy(params, policy, 30, 3, &clipped);
  double sum2 = 0;
  int count = 0;
  for (const auto& trial : noisy.trials)
    for (int t = 0; t <= params.horizon; ++t, ++count) {
      const double e = trial.U(t, 0) - (-2.0 * trial.X(t, 0) - trial.X(t, 1) + 4.0);
      sum2 += e * e;
    }
  // 2280 draws: the sample variance is within 10 % of 0.25 (about 3.4 standard errors).
  CHECK(sum2 / count == Approx(0.25).epsilon(0.1));

  // One seed, two policies: the same initial states (trial i's own stream).
  CHECK(noisy.trials[0].X_true.row(0) == set.trials[0].X_true.row(0));
  CHECK(noisy.trials[7].X_true.row(0) == set.trials[7].X_true.row(0));
}

TEST_CASE("the arm's linearised test controller run as a policy tracks like the controller", "[sim][policy][arm]") {
  const ArmSetup arm;
  const hgp::ArmModel& model = arm.model;
  const hgp::ArmParams& params = arm.params;
  const hgp::ArmPlan& plan = arm.plan;
  std::string error;
  const hgp_test::TempDir dir("hgp_test_policy_arm");
  const std::string path = (dir / "scenario.json").string();
  REQUIRE(hgp::write_scenario(path, hgp::arm_scenario(model, params, plan), &error));
  hgp::LinearPolicy policy;
  REQUIRE(policy.load(path, {"arm", hgp::kArmStateDim, hgp::kArmDof, params.horizon, params.dt}, &error));
  std::vector<hgp::ArmTrial> trials;
  int clipped = 0;
  REQUIRE(hgp::simulate_arm_policy(model, params, policy, 3, 5, &trials, &clipped, &error));
  REQUIRE(trials.size() == 3);
  const hgp::Scenario& s = policy.scenario();
  for (const auto& trial : trials) {
    // Both contacts, in the rows the datasets' controller makes them (arm_params.hpp).
    CHECK(trial.platform_contact_step >= 19);
    CHECK(trial.platform_contact_step <= 23);
    CHECK(trial.edge_contact_step >= 47);
    CHECK(trial.edge_contact_step <= 55);
    // The recorded torque is K_t x_t + k_t + e_t with e_t of covariance S_t: the whitened
    // residual's squared norm averages n_u = 7 over the 101 rows (chi-square, sd 1.0 / 7).
    double whitened = 0;
    for (int t = 0; t <= params.horizon; ++t) {
      const Eigen::VectorXd e = trial.U.row(t).transpose() - (s.gain(t) * trial.X.row(t).transpose() + s.offset(t));
      whitened += e.dot(Eigen::MatrixXd(s.noise_cov(t)).ldlt().solve(e));
    }
    CHECK(whitened / (params.horizon + 1) == Approx(7.0).margin(1.5));
  }
  CHECK(clipped == 0);
}

TEST_CASE("the arm's tip cost is the squared tip error in cm^2 to first order", "[sim][policy][arm]") {
  const ArmSetup arm;
  const hgp::ArmModel& model = arm.model;
  const hgp::ArmParams& params = arm.params;
  const hgp::ArmPlan& plan = arm.plan;
  std::string error;
  const hgp_test::TempDir dir("hgp_test_tip_cost");
  REQUIRE(hgp::write_arm_tip_cost(model, params, plan, dir.string(), &error));
  std::string text;
  REQUIRE(hgp::read_input_file((dir / "tip_cost.json").string(), 1 << 26, &text, &error));
  const nlohmann::json cost = nlohmann::json::parse(text);
  REQUIRE(cost["x_target"].size() == size_t(params.horizon + 1));
  Eigen::MatrixXd Q(hgp::kArmStateDim, hgp::kArmStateDim);
  for (int i = 0; i < hgp::kArmStateDim; ++i)
    for (int j = 0; j < hgp::kArmStateDim; ++j) Q(i, j) = cost["x_weight"][size_t(i)][size_t(j)];
  CHECK(Q.bottomRows(hgp::kArmDof).isZero());  // velocities unweighted

  // A test-controller trial: the quadratic form against the true squared distance of the tip
  // (features f0..f2) from the reference tip(q_ref,t), summed over the trial. The first-order
  // form with each step's own Jacobian is within 5 % of it; the one weight matrix the runtime
  // takes (the mean Jacobian's) within 10 % over the trial, dominated by the contacts where the
  // reference presses on (in free motion alone it is ~27 % over: J_t differs from the mean).
  std::mt19937_64 rng(11);
  hgp::ArmDataPtr d = hgp::make_arm_data(model);
  const hgp::ArmTrial trial = hgp::simulate_arm_trial(model, params, plan, params.test_gain_scale, rng, d.get());
  hgp::ArmDataPtr scratch = hgp::make_arm_data(model);
  double quadratic = 0, per_step_jacobian = 0, exact = 0;
  for (int t = 0; t <= params.horizon; ++t) {
    Eigen::VectorXd dx = trial.X.row(t).transpose();
    for (int i = 0; i < hgp::kArmStateDim; ++i) dx[i] -= cost["x_target"][size_t(t)][size_t(i)].get<double>();
    quadratic += dx.dot(Q * dx);
    Eigen::Vector3d tip_ref;
    Eigen::Matrix3d rotation;
    hgp::ArmJacobian J;
    hgp::arm_tip_kinematics(model, scratch.get(), plan.q_reference.row(t).transpose(), &tip_ref, &rotation, &J);
    per_step_jacobian += 1e4 * (J.topRows<3>() * dx.head(hgp::kArmDof)).squaredNorm();
    exact += 1e4 * (trial.F.row(t).head<3>().transpose() - tip_ref).squaredNorm();
  }
  CHECK(exact > 100.0);  // the compliant arm lags, and contacts hold it back by centimetres
  CHECK(per_step_jacobian == Approx(exact).epsilon(0.05));
  CHECK(quadratic == Approx(exact).epsilon(0.10));
}
