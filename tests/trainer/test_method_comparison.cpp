// hgp-train compare's data: the most likely component per step, shape checks, and the
// figure through the program.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "method_comparison.hpp"

namespace {

// A 2-D report whose heavier component changes at step 2.
nlohmann::json two_component_report(const std::string& method) {
  using nlohmann::json;
  json mixture = json::array();
  for (int t = 0; t < 4; ++t) {
    const double w = t < 2 ? 0.7 : 0.3;
    mixture.push_back(json::array({
        {{"mode", 0}, {"weight", w}, {"mean", {1.0 * t, 10.0}}, {"cov", {{4.0, 0.0}, {0.0, 1.0}}}},
        {{"mode", 1}, {"weight", 1 - w}, {"mean", {-1.0 * t, 20.0}}, {"cov", {{9.0, 0.5}, {0.5, 0.25}}}},
    }));
  }
  return {{"method", method},
          {"nll_mean", -1.5},
          {"rmse", 0.25},
          {"scenario", {{"n_x", 2}, {"dt", 0.05}, {"horizon", 3}}},
          {"per_step", {{"mixture", mixture}}}};
}

hgp::TrialSet two_trials() {
  hgp::TrialSet set;
  set.n_x = 2;
  set.n_u = 1;
  for (int k = 0; k < 2; ++k) {
    hgp::Trial trial;
    trial.id = k;
    trial.X = Eigen::MatrixXd::Constant(6, 2, double(k));
    trial.U = Eigen::MatrixXd::Zero(6, 1);
    trial.F = Eigen::MatrixXd::Zero(6, 0);
    set.trials.push_back(trial);
  }
  return set;
}

}  // namespace

TEST_CASE("compare takes the heaviest component's mean and standard deviation per step", "[trainer][compare]") {
  hgp::MethodTrack track;
  std::string error;
  REQUIRE(hgp::method_track(two_component_report("hgp"), "a.json", &track, &error));
  CHECK(track.label == "hgp");
  CHECK(track.horizon == 3);
  REQUIRE(track.mean.size() == 4);
  CHECK(track.mean[1][0] == 1.0);   // component 0 (weight 0.7)
  CHECK(track.mean[1][1] == 10.0);
  CHECK(track.std_dev[1][0] == 2.0);
  CHECK(track.mean[3][0] == -3.0);  // component 1 (weight 0.7) from step 2 on
  CHECK(track.std_dev[3][0] == 3.0);
  CHECK(track.std_dev[3][1] == 0.5);

  nlohmann::json data;
  REQUIRE(hgp::comparison_plot_data({track, track}, {1}, 0.05, two_trials(), "T", &data, &error));
  CHECK(data["methods"].size() == 2);
  CHECK(data["methods"][0]["mean"][0][3] == 20.0);  // dimension 1 only
  CHECK(data["test"].size() == 2);
  CHECK(data["test"][1][0].size() == 4);  // trials cut at the longest horizon + 1
}

TEST_CASE("compare refuses reports that do not fit, naming the file and the field", "[trainer][compare]") {
  hgp::MethodTrack track;
  std::string error;
  nlohmann::json doc = two_component_report("gp");
  doc["per_step"]["mixture"][2][0]["mean"] = {1.0};
  CHECK_FALSE(hgp::method_track(doc, "b.json", &track, &error));
  CHECK(error == "b.json: per_step.mixture[2]: a component without weight, mean (2) or cov");
  CHECK_FALSE(hgp::method_track(nlohmann::json::object(), "c.json", &track, &error));
  CHECK(error.find("c.json: not an hgp-train eval/baseline JSON") == 0);
  doc = two_component_report("gp");
  doc["per_step"]["mixture"][1][1]["cov"][0] = {1.0, NAN};
  CHECK_FALSE(hgp::method_track(doc, "d.json", &track, &error));

  REQUIRE(hgp::method_track(two_component_report("gp"), "e.json", &track, &error));
  nlohmann::json data;
  CHECK_FALSE(hgp::comparison_plot_data({track}, {2}, 0.05, two_trials(), "T", &data, &error));
  CHECK(error == "dimension 2 outside 0..1");
  hgp::TrialSet three_d = two_trials();
  three_d.n_x = 3;
  CHECK_FALSE(hgp::comparison_plot_data({track}, {0}, 0.05, three_d, "T", &data, &error));
  CHECK(error == "the test trials have n_x = 3, the predictions 2");
}
