// hgp-plan's parts (daemon/planner/): the candidate policies (the hand-tuned one exactly at
// theta = identity, gains scaled about the set point, piecewise-linear offsets), the CEM's
// refit to the elite, and the cost file's checks.
#include <catch2/catch.hpp>

#include <filesystem>
#include <unistd.h>

#include "output_file.hpp"
#include "planner/cross_entropy.hpp"
#include "planner/plan_cost.hpp"
#include "planner/policy_family.hpp"

namespace {

// n_x 2, n_u 1, horizon 10, a PD controller tracking a ramp: K constant, k_t per step.
hgp::Scenario ramp_scenario() {
  hgp::Scenario s = hgp::make_time_invariant_scenario(Eigen::Vector2d(0, 0), Eigen::Matrix2d::Identity(), 10, 0.1,
                                                      Eigen::RowVector2d(-2, -1), Eigen::VectorXd::Constant(1, 0),
                                                      Eigen::MatrixXd::Constant(1, 1, 0.01));
  s.policy_steps = 11;
  s.K.clear();
  s.k.clear();
  s.S.clear();
  for (int t = 0; t <= 10; ++t) {
    s.K.insert(s.K.end(), {-2.0, -1.0});
    s.k.push_back(2.0 * 0.1 * t);  // tracks position 0.1 t
    s.S.push_back(0.01);
  }
  return s;
}

}  // namespace

TEST_CASE("the policy family is the hand-tuned policy at identity and scales about its set point",
          "[planner]") {
  const hgp::Scenario s = ramp_scenario();
  std::string error;
  REQUIRE(hgp::validate_scenario(s, &error));
  const hgpd::PolicyFamily family(s, 3);
  CHECK(family.dims() == 4);
  CHECK(family.gain_steps() == 1);  // K constant: one gain per candidate
  CHECK(family.offsets(family.identity()) == s.k);
  CHECK(family.gains(family.identity()) == std::vector<double>{-2.0, -1.0});

  // s = 1.5: u = 1.5 (K x + k_t): still zero at the set point x = (0.1 t, 0).
  std::vector<double> theta{1.5, 0.0, 0.0, 0.0};
  const hgp::Scenario scaled = family.scenario(theta);
  REQUIRE(hgp::validate_scenario(scaled, &error));
  for (int t = 0; t <= 10; ++t)
    CHECK(scaled.gain(t) * Eigen::Vector2d(0.1 * t, 0) + scaled.offset(t) == Eigen::VectorXd::Zero(1));

  // Knots at t = 0, 5, 10 with values 1, -1, 3: linear in between.
  theta = {1.0, 1.0, -1.0, 3.0};
  CHECK(family.offset(theta, 0, 0) == 1.0);
  CHECK(family.offset(theta, 5, 0) == -1.0);
  CHECK(family.offset(theta, 10, 0) == 3.0);
  CHECK(family.offset(theta, 2, 0) == Approx(1.0 - 2.0 * 2 / 5));
  CHECK(family.offset(theta, 8, 0) == Approx(-1.0 + 4.0 * 3 / 5));
  const std::vector<double> k = family.offsets(theta);
  CHECK(k[8] == Approx(s.k[8] - 1.0 + 4.0 * 3 / 5));

  // A gain that changes with t is sent per step.
  hgp::Scenario varying = s;
  varying.K[4] = -2.5;
  CHECK(hgpd::PolicyFamily(varying, 1).gain_steps() == 11);
  CHECK(hgpd::PolicyFamily(varying, 1).gains({2.0, 0.0}).size() == 22);
}

TEST_CASE("the cross-entropy search refits to its elite", "[planner]") {
  hgpd::CrossEntropySearch search({0.0, 0.0}, {1.0, 2.0}, 7);
  const std::vector<std::vector<double>> population{{4, 40}, {1, 10}, {3, 30}, {2, 20}};
  const std::vector<double> costs{4, 1, 3, 2};
  CHECK(hgpd::cost_order(costs) == std::vector<int>{1, 3, 2, 0});
  search.refit(population, costs, 2, 0.01);
  CHECK(search.mean() == std::vector<double>{1.5, 15.0});
  CHECK(search.sd()[0] == Approx(0.5));
  CHECK(search.sd()[1] == Approx(5.0));
  // Identical elites: the sd stops at 1 % of its start.
  search.refit({{1, 1}, {1, 1}, {9, 9}}, {0, 0, 1}, 2, 0.01);
  CHECK(search.sd() == std::vector<double>{0.01, 0.02});
  const std::vector<double> draw = search.sample();
  CHECK(std::fabs(draw[0] - 1.0) < 0.1);
}

TEST_CASE("a cost file is read strictly, with the field in the error", "[planner]") {
  const auto dir = std::filesystem::temp_directory_path() / ("hgp_test_plan_cost_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "cost.json").string();
  std::string error;
  auto read = [&](const std::string& text, hgpd::PlanCost* cost) {
    REQUIRE(hgp::write_output_file(path, text, &error));
    return hgpd::read_plan_cost(path, 2, 1, 3, cost, &error);
  };
  hgpd::PlanCost cost;
  REQUIRE(read(R"({"kind": "quadratic", "x_target": [[1, 0]], "x_weight": [[1, 0], [0, 2]], "u_weight": [[0.1]]})",
               &cost));
  CHECK(cost.x_target.size() == 1);
  CHECK(cost.u_weight[0][0] == 0.1);
  REQUIRE(read(R"({"kind": "saturating", "x_target": [[0,0],[1,0],[2,0],[3,0]], "x_weight": [[1,0],[0,1]]})", &cost));
  CHECK(cost.x_target.size() == 4);
  CHECK(cost.kind == hgp::rollout_batch_request_t::COST_SATURATING);

  CHECK_FALSE(read(R"({"kind": "quadratic", "x_target": [[0,0],[1,0]], "x_weight": [[1,0],[0,1]]})", &cost));
  CHECK(error.find("x_target has 2 rows") != std::string::npos);
  CHECK_FALSE(read(R"({"kind": "quadratic", "x_target": [[0,0]], "x_weight": [[1,1],[0,1]]})", &cost));
  CHECK(error.find("x_weight is not symmetric") != std::string::npos);
  CHECK_FALSE(read(R"({"kind": "cubic", "x_target": [[0,0]], "x_weight": [[1,0],[0,1]]})", &cost));
  CHECK(error.find("kind") != std::string::npos);
  CHECK_FALSE(read(R"({"kind": "quadratic", "x_target": [[0,0,0]], "x_weight": [[1,0],[0,1]]})", &cost));
  CHECK(error.find("x_target[0] must hold 2 numbers") != std::string::npos);
  CHECK_FALSE(read(R"({"kind": "quadratic", "x_target": [[0,0]], "x_weight": [[1,0],[0,1]], "Q": 1})", &cost));
  CHECK(error.find("unknown key Q") != std::string::npos);
  CHECK_FALSE(read(R"({"kind": "saturating", "x_target": [[0,0]], "x_weight": [[1,0],[0,1]], "u_weight": [[1]]})",
                   &cost));
  CHECK(error.find("quadratic cost only") != std::string::npos);
  CHECK_FALSE(read("not json", &cost));
  CHECK(error.find("cost.json: not a JSON object") != std::string::npos);
  std::filesystem::remove_all(dir);
}
