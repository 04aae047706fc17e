// Scenario JSON: round trips, the hgp_policy view, and one rejection per rule of scenario.hpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <sys/stat.h>

#include "scenario.hpp"
#include "temp_dir.hpp"

using hgp::Scenario;

namespace {

// A valid 2-state, 1-action scenario with a placeholder for one replaced piece.
std::string scenario_json(const std::string& policy = R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])",
                          const std::string& horizon = "75", const std::string& dt = "0.05",
                          const std::string& x0_cov = "[[0.0025, 0], [0, 0.0025]]",
                          const std::string& x0_mean = "[0, 0]") {
  return "{\"x0_mean\": " + x0_mean + ", \"x0_cov\": " + x0_cov + ", \"horizon\": " + horizon +
         ", \"dt\": " + dt + ", \"policy\": {" + policy + "}}";
}

// Parses text that must fail; returns the error.
std::string parse_error(const std::string& text) {
  Scenario s;
  std::string error;
  const bool ok = hgp::parse_scenario(text, "s.json", &s, &error);
  INFO(text);
  REQUIRE_FALSE(ok);
  CHECK(error.find('\n') == std::string::npos);  // one line
  CHECK(error.rfind("s.json: ", 0) == 0);        // names the source
  CHECK(s.n_x == 0);                              // left empty
  return error;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) return false;
  return true;
}

void require_same(const Scenario& a, const Scenario& b) {
  CHECK(a.n_x == b.n_x);
  CHECK(a.n_u == b.n_u);
  CHECK(a.horizon == b.horizon);
  CHECK(std::memcmp(&a.dt, &b.dt, sizeof(double)) == 0);
  CHECK(a.policy_steps == b.policy_steps);
  CHECK(same_bits(a.x0_mean, b.x0_mean));
  CHECK(same_bits(a.x0_cov, b.x0_cov));
  CHECK(same_bits(a.K, b.K));
  CHECK(same_bits(a.k, b.k));
  CHECK(same_bits(a.S, b.S));
  CHECK(same_bits(a.u_min, b.u_min));
  CHECK(same_bits(a.u_max, b.u_max));
}

}  // namespace

TEST_CASE("a scenario parses into flat row-major storage", "[sim][scenario]") {
  Scenario s;
  std::string error;
  REQUIRE(hgp::parse_scenario(scenario_json(), "s.json", &s, &error));
  CHECK(s.n_x == 2);
  CHECK(s.n_u == 1);
  CHECK(s.horizon == 75);
  CHECK(s.dt == 0.05);
  CHECK(s.policy_steps == 1);
  CHECK(s.K == std::vector<double>{-2.0, -1.0});
  CHECK(s.k == std::vector<double>{4.0});
  CHECK(s.S == std::vector<double>{0.25});
  CHECK(s.u_min.empty());
  CHECK(s.u_max.empty());
  CHECK(s.gain(40)(0, 1) == -1.0);  // time-invariant: any step reads entry 0
  CHECK(s.cov()(1, 1) == 0.0025);
}

TEST_CASE("write then read reproduces every double bit for bit", "[sim][scenario]") {
  const double awkward[] = {0.1, 1.0 / 3.0, 1e-300, -0.0, 1e12, 5e-324, 2.0 / 7.0};  // 1e12: the cap
  Eigen::VectorXd mean(3);
  mean << awkward[0], awkward[1], awkward[3];
  Eigen::MatrixXd cov(3, 3);
  cov << 1.0 / 3.0, 0.1, 0.0, 0.1, 2.0 / 7.0, 1e-300, 0.0, 1e-300, 1e-3;
  Eigen::MatrixXd K(2, 3);
  K << awkward[0], awkward[1], awkward[2], awkward[4], awkward[5], awkward[6];
  Eigen::VectorXd k(2);
  k << -0.0, 123456789.123456789;
  Eigen::MatrixXd S(2, 2);
  S << 0.3, 0.1, 0.1, 0.7;
  Scenario s = hgp::make_time_invariant_scenario(mean, cov, 12, 0.05, K, k, S);
  s.u_min = {-1.5, -0.1};
  s.u_max = {1.5, 0.1};

  const hgp_test::TempDir dir("hgp_test_scenario");
  const std::string path = (dir / "round_trip.json").string();
  std::string error;
  REQUIRE(hgp::write_scenario(path, s, &error));
  Scenario back;
  REQUIRE(hgp::read_scenario(path, &back, &error));
  require_same(s, back);
  CHECK(std::signbit(back.x0_mean[2]));  // -0.0 survives
}

TEST_CASE("time-varying policies: lists, broadcast and round trip", "[sim][scenario]") {
  // k per step (a PD controller tracking a reference), K and S constant: broadcast.
  std::string k_list = "[";
  for (int t = 0; t < 4; ++t) k_list += (t ? ", [" : "[") + std::to_string(t) + ".5]";
  k_list += "]";
  Scenario s;
  std::string error;
  REQUIRE(hgp::parse_scenario(
      scenario_json("\"K\": [[-2, -1]], \"k\": " + k_list + ", \"S\": [[0.25]]", "3"), "s.json",
      &s, &error));
  CHECK(s.policy_steps == 4);
  REQUIRE(s.K.size() == 8);
  REQUIRE(s.S.size() == 4);
  for (int t = 0; t < 4; ++t) {
    CHECK(s.offset(t)(0) == t + 0.5);
    CHECK(s.gain(t)(0, 0) == -2.0);
    CHECK(s.noise_cov(t)(0, 0) == 0.25);
  }
  // Written as lists; reads back identical.
  std::string text;
  REQUIRE(hgp::format_scenario(s, &text, &error));
  Scenario back;
  REQUIRE(hgp::parse_scenario(text, "back", &back, &error));
  require_same(s, back);
}

TEST_CASE("fill_hgp_policy points into row-major storage", "[sim][scenario]") {
  // n_u = 2, n_x = 3, two steps: K[t][r][c] = 100 t + 10 r + c.
  const std::string K = "[[[0, 1, 2], [10, 11, 12]], [[100, 101, 102], [110, 111, 112]]]";
  const std::string text =
      "{\"x0_mean\": [1, 2, 3], \"x0_cov\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"horizon\": 2,"
      " \"dt\": 0.1, \"policy\": {\"K\": " + K + ", \"k\": [[1, 2], [3, 4]],"
      " \"S\": [[[1, 0.5], [0.5, 2]], [[3, 0], [0, 4]]], \"u_min\": [-1, -2], \"u_max\": [1, 2]}}";
  Scenario s;
  std::string error;
  REQUIRE(hgp::parse_scenario(text, "s.json", &s, &error));
  hgp_policy policy;
  hgp::fill_hgp_policy(s, &policy);
  CHECK(policy.n_steps == 2);
  for (int t = 0; t < 2; ++t)
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) CHECK(policy.K[(t * 2 + r) * 3 + c] == 100 * t + 10 * r + c);
  CHECK(policy.k[3] == 4.0);
  CHECK(policy.S[1] == 0.5);  // step 0, row 0, col 1
  CHECK(policy.S[7] == 4.0);  // step 1, row 1, col 1
  CHECK(policy.u_min[1] == -2.0);
  CHECK(policy.u_max[0] == 1.0);
  CHECK(policy.K == s.K.data());

  s.u_min.clear();
  s.u_max.clear();
  hgp::fill_hgp_policy(s, &policy);
  CHECK(policy.u_min == nullptr);
  CHECK(policy.u_max == nullptr);
}

TEST_CASE("keys: missing, unknown and duplicated are errors", "[sim][scenario]") {
  CHECK_THAT(parse_error(R"({"x0_mean": [0], "x0_cov": [[1]], "horizon": 1, "policy": {}})"),
             Catch::Contains("dt is missing"));
  CHECK_THAT(parse_error(scenario_json().substr(0, scenario_json().size() - 1) +
                         ", \"seed\": 3}"),
             Catch::Contains("seed is not a known key"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]], "gain": 1)")),
             Catch::Contains("policy.gain is not a known key"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4])")),
             Catch::Contains("policy.S is missing"));
  CHECK_THAT(parse_error(R"({"dt": 0.1, )" + scenario_json().substr(1)),
             Catch::Contains("'dt' appears twice"));
  CHECK_THAT(parse_error("[1, 2]"), Catch::Contains("top level is not an object"));
  CHECK_THAT(parse_error(scenario_json("1")), Catch::Contains("invalid JSON"));
}

TEST_CASE("shapes: every array must have its size", "[sim][scenario]") {
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75",
                                       "0.05", "[[1, 0], [0, 1], [0, 0]]")),
             Catch::Contains("x0_cov has 3 rows, expected 2"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75",
                                       "0.05", "[[1, 0], [0]]")),
             Catch::Contains("x0_cov[1] has 1 entries, expected 2"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75",
                                       "0.05", "[1, 0]")),
             Catch::Contains("x0_cov is not a matrix"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75",
                                       "0.05", "[[1]]", "[]")),
             Catch::Contains("x0_mean is empty"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1, 0]], "k": [4], "S": [[0.25]])")),
             Catch::Contains("policy.K[0] has 3 entries, expected 2"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4, 5], "S": [[0.25]])")),
             Catch::Contains("policy.k has 2 entries, expected 1"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25, 0]])")),
             Catch::Contains("policy.S[0] has 2 entries, expected 1"));
  CHECK_THAT(parse_error(scenario_json(R"("K": -2, "k": [4], "S": [[0.25]])")),
             Catch::Contains("policy.K is neither a matrix"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": 4, "S": [[0.25]])")),
             Catch::Contains("policy.k is neither a vector"));
  CHECK_THAT(parse_error(scenario_json(
                 R"("K": [[-2, -1]], "k": [4], "S": [[0.25]], "u_max": [1, 2])")),
             Catch::Contains("policy.u_max has 2 entries, expected 1"));
  // Policy lists: at least horizon entries, and equally long.
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [[4], [4]], "S": [[0.25]])",
                                       "3")),
             Catch::Contains("policy has 2 steps, fewer than horizon 3"));
  CHECK_THAT(parse_error(scenario_json(
                 R"("K": [[[-2, -1]], [[-2, -1]]], "k": [[4], [4], [4]], "S": [[0.25]])", "2")),
             Catch::Contains("policy.k has 3 steps, other policy lists have 2"));
  CHECK_THAT(parse_error(scenario_json(
                 R"("K": [[[-2, -1]], [[-2, -1]]], "k": [4], "S": [[[0.25]], [[0.25, 1]]])", "2")),
             Catch::Contains("policy.S[1][0] has 2 entries, expected 1"));
}

TEST_CASE("values: non-numbers, non-finite and huge numbers", "[sim][scenario]") {
  auto with_mean = [](const std::string& mean) {
    return scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75", "0.05",
                         "[[1, 0], [0, 1]]", mean);
  };
  CHECK_THAT(parse_error(with_mean(R"([0, "1"])")), Catch::Contains("x0_mean[1] is not a number"));
  CHECK_THAT(parse_error(with_mean("[0, true]")), Catch::Contains("x0_mean[1] is not a number"));
  CHECK_THAT(parse_error(with_mean("[null, 0]")), Catch::Contains("x0_mean[0] is not a number"));
  CHECK_THAT(parse_error(with_mean("[0, 1e400]")), Catch::Contains("not finite"));
  CHECK_THAT(parse_error(with_mean("[-1e400, 0]")), Catch::Contains("not finite"));
  CHECK_THAT(parse_error(with_mean("[0, 1e200]")),
             Catch::Contains("x0_mean[1] = 1e+200 is out of range"));
  // Issue 16: 1e100 passed in 47f312b and eval reported an NLL of 7e201 with a null spread.
  CHECK_THAT(parse_error(with_mean("[1e100, 0]")),
             Catch::Contains("x0_mean[0] = 1e+100 is out of range (|value| > 1e12, kScenarioMaxMagnitude)"));
  CHECK_THAT(parse_error(with_mean("[0, -1.0000001e12]")), Catch::Contains("x0_mean[1] = "));
  CHECK_THAT(parse_error(with_mean("[NaN, 0]")), Catch::Contains("invalid JSON"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [["a", -1]], "k": [4], "S": [[0.25]])")),
             Catch::Contains("policy.K[0][0] is not a number"));
}

TEST_CASE("covariances must be symmetric positive semi-definite", "[sim][scenario]") {
  auto with_cov = [](const std::string& cov) {
    return scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])", "75", "0.05", cov);
  };
  CHECK_THAT(parse_error(with_cov("[[1, 0.5], [0.4, 1]]")),
             Catch::Contains("x0_cov is not symmetric"));
  CHECK_THAT(parse_error(with_cov("[[1, 2], [2, 1]]")),
             Catch::Contains("x0_cov is not positive semi-definite"));
  CHECK_THAT(parse_error(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[-0.25]])")),
             Catch::Contains("policy.S is not positive semi-definite"));
  CHECK_THAT(parse_error(scenario_json(
                 R"("K": [[-2, -1]], "k": [4], "S": [[[0.25]], [[0.25]], [[-1e-3]]])", "3")),
             Catch::Contains("policy.S[2] is not positive semi-definite"));
  // Singular but PSD is fine (a deterministic component), and so is all zeros.
  Scenario s;
  std::string error;
  CHECK(hgp::parse_scenario(with_cov("[[1, 1], [1, 1]]"), "s.json", &s, &error));
  CHECK(hgp::parse_scenario(scenario_json(R"("K": [[-2, -1]], "k": [4], "S": [[0]])"), "s.json",
                            &s, &error));
}

TEST_CASE("horizon, dt and bounds", "[sim][scenario]") {
  const std::string policy = R"("K": [[-2, -1]], "k": [4], "S": [[0.25]])";
  CHECK_THAT(parse_error(scenario_json(policy, "0")),
             Catch::Contains("horizon 0 outside 1..10000 (kMaxScenarioHorizon)"));
  CHECK_THAT(parse_error(scenario_json(policy, "-3")),
             Catch::Contains("horizon -3 outside 1..10000 (kMaxScenarioHorizon)"));
  CHECK_THAT(parse_error(scenario_json(policy, "7.5")),
             Catch::Contains("horizon is not an integer"));
  CHECK_THAT(parse_error(scenario_json(policy, "\"75\"")),
             Catch::Contains("horizon is not an integer"));
  CHECK_THAT(parse_error(scenario_json(policy, "9999999999999")),
             Catch::Contains("horizon 9999999999999 outside 1..10000 (kMaxScenarioHorizon)"));
  // Issue 16: a horizon of a million steps (about an hour of rollout) is refused with the cap,
  // where it was accepted; 2e6 as a float names itself and the range.
  CHECK_THAT(parse_error(scenario_json(policy, "1000000")),
             Catch::Contains("horizon 1000000 outside 1..10000 (kMaxScenarioHorizon)"));
  CHECK_THAT(parse_error(scenario_json(policy, "2e6")),
             Catch::Contains("horizon is not an integer: 2000000.0 (must be in 1..10000"));
  CHECK_THAT(parse_error(scenario_json(policy, "10001")), Catch::Contains("outside 1..10000"));
  Scenario longest;
  std::string longest_error;
  CHECK(hgp::parse_scenario(scenario_json(policy, "10000"), "s.json", &longest, &longest_error));
  CHECK_THAT(parse_error(scenario_json(policy, "75", "0")), Catch::Contains("dt must be > 0"));
  CHECK_THAT(parse_error(scenario_json(policy, "75", "-0.05")), Catch::Contains("dt must be > 0"));
  CHECK_THAT(parse_error(scenario_json(policy + R"(, "u_min": [2], "u_max": [1])")),
             Catch::Contains("policy.u_min[0] is greater than policy.u_max[0]"));
  // One bound alone is allowed.
  Scenario s;
  std::string error;
  REQUIRE(hgp::parse_scenario(scenario_json(policy + R"(, "u_max": [1])"), "s.json", &s, &error));
  CHECK(s.u_min.empty());
  CHECK(s.u_max == std::vector<double>{1.0});
}

TEST_CASE("file errors and invalid in-memory scenarios", "[sim][scenario]") {
  Scenario s;
  std::string error;
  CHECK_FALSE(hgp::read_scenario("/nonexistent/dir/s.json", &s, &error));
  CHECK_THAT(error, Catch::Contains("/nonexistent/dir/s.json: cannot open"));

  REQUIRE(hgp::parse_scenario(scenario_json(), "s.json", &s, &error));
  CHECK(hgp::validate_scenario(s, &error));
  Scenario bad = s;
  bad.K.pop_back();
  CHECK_FALSE(hgp::validate_scenario(bad, &error));
  CHECK_THAT(error, Catch::Contains("policy.K has 1 values, expected 2"));
  bad = s;
  bad.x0_mean[0] = std::numeric_limits<double>::quiet_NaN();
  const hgp_test::TempDir dir("hgp_test_scenario");
  CHECK_FALSE(hgp::write_scenario((dir / "never.json").string(), bad, &error));
  CHECK_THAT(error, Catch::Contains("x0_mean[0] is not finite"));
  CHECK_FALSE(std::filesystem::exists(dir / "never.json"));
  bad = s;
  bad.dt = 0.0;
  CHECK_FALSE(hgp::validate_scenario(bad, &error));
  CHECK_THAT(error, Catch::Contains("dt must be > 0"));
  CHECK_FALSE(hgp::write_scenario("/nonexistent/dir/s.json", s, &error));
  CHECK_THAT(error, Catch::Contains("cannot open for writing"));
}

TEST_CASE("a key with a NUL or escape bytes is named whole and escaped", "[sim][scenario]") {
  // 47f312b cut the message at the NUL: the whole error read "d".
  const std::string text = scenario_json().substr(0, scenario_json().size() - 1) + ", \"d\\u0000x\\u001b[2J\": 1}";
  const std::string error = parse_error(text);
  CHECK_THAT(error, Catch::Contains("d\\x00x\\x1b[2J is not a known key"));
  CHECK(error.find('\0') == std::string::npos);
  CHECK(error.find('\x1b') == std::string::npos);
}

TEST_CASE("a scenario path that is a FIFO or a device is refused at once", "[sim][scenario]") {
  const hgp_test::TempDir dir("hgp_test_scenario");
  const std::string fifo = (dir / "scenario.fifo").string();
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  Scenario s;
  std::string error;
  CHECK_FALSE(hgp::read_scenario(fifo, &s, &error));
  CHECK_THAT(error, Catch::Contains("is a FIFO, not a regular file"));
  CHECK_FALSE(hgp::read_scenario("/dev/zero", &s, &error));
  CHECK_THAT(error, Catch::Contains("is a character device"));
}
