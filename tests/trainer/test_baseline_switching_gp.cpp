// Tests of the paper's two ablations (Fig. 6d): switching_pair_modes' labels against a hand
// count; the switching GP and no-reset end to end on seeded sliding-mass D15 data, where the
// reset map is what makes a slip jump to 5 m/s: without it (no-reset) the prediction has no
// slip, and the switching GP, whose experts have the jumps in their data, does.
#include <catch2/catch.hpp>

#include <string>

#include "baseline_switching_gp.hpp"
#include "eval_runner.hpp"
#include "fit_pipeline.hpp"
#include "sliding_mass.hpp"
#include "temp_dir.hpp"

namespace {

hgp::TrialSet trials_of_lengths(std::vector<int> lengths) {
  hgp::TrialSet set;
  set.n_x = 1;
  set.n_u = 1;
  for (size_t r = 0; r < lengths.size(); ++r) {
    hgp::Trial trial;
    trial.id = int(r);
    trial.X = Eigen::MatrixXd::Zero(lengths[r], 1);
    trial.U = Eigen::MatrixXd::Zero(lengths[r], 1);
    trial.F.resize(lengths[r], 0);
    set.trials.push_back(trial);
  }
  return set;
}

// Largest state velocity (x1) over a step's components of at least `min_weight`.
double fastest_component(const hgp::GaussianMixture& mixture, double min_weight) {
  double fastest = -1e300;
  for (int k = 0; k < mixture.size(); ++k)
    if (mixture.weight[k] >= min_weight) fastest = std::max(fastest, mixture.mean[k][1]);
  return fastest;
}

}  // namespace

TEST_CASE("switching_pair_modes: the next row's mode, small modes folded, renumbered", "[trainer][baseline]") {
  // Two trials of 4 and 3 rows; labels (rows) 5 5 7 7 | 7 2 7. Pairs take the next row's label:
  // 5 7 7 | 2 7. Mode 2 has 1 pair (< 2): folded into its pair's current mode 7. Mode 5 has 1
  // pair too, its current mode is 5 itself (small), so it goes to the largest mode, 7.
  const hgp::TrialSet set = trials_of_lengths({4, 3});
  std::vector<int> per_mode;
  const std::vector<int32_t> modes = hgp::switching_pair_modes(set, {5, 5, 7, 7, 7, 2, 7}, 2, &per_mode);
  CHECK(modes == std::vector<int32_t>{0, 0, 0, 0, 0});
  CHECK(per_mode == std::vector<int>{5});
  // With min 1 nothing is folded; numbering follows first appearance: 5 -> 0, 7 -> 1, 2 -> 2.
  const std::vector<int32_t> all = hgp::switching_pair_modes(set, {5, 5, 7, 7, 7, 2, 7}, 1, &per_mode);
  CHECK(all == std::vector<int32_t>{0, 1, 1, 2, 1});
  CHECK(per_mode == std::vector<int>{1, 3, 1});
}

TEST_CASE("ablations on the sliding mass: no-reset never slips, the switching GP does", "[trainer][baseline][e2e]") {
  const std::uint64_t seed = 3;
  const hgp::SlidingMassData data = hgp::generate_sliding_mass_data(hgp::SlidingMassParams(), seed);
  hgp_test::TempDir dir("hgp_ablation");
  REQUIRE_FALSE(dir.path.empty());
  std::string error;
  REQUIRE(hgp::write_sliding_mass_data(data, dir.path, &error));
  hgp::FitOptions fit;
  fit.dpgmm.seed = fit.gp.seed = fit.guard.seed = seed;
  fit.dpgmm.threads = fit.gp.threads = fit.guard.threads = 2;
  hgp::ModelSpec model;
  hgp::FitReport report;
  REQUIRE(hgp::fit_hybrid_model(hgp::to_trial_set(data.d15_train), fit, &model, &report, &error));
  const std::string model_path = dir.path + "/d15.hgp";
  REQUIRE(hgp::save_model(model, model_path, &error));

  hgp::EvalOptions eval;
  eval.model_path = model_path;
  eval.test_path = dir.path + "/D15_test.csv";
  eval.scenario_path = dir.path + "/scenario.json";
  eval.mc_samples = 1000;
  eval.seed = seed;
  hgp::PredictionReport ours, no_reset;
  hgp::TrialSet test;
  REQUIRE(hgp::run_eval(eval, &ours, &test, &error));
  eval.ignore_reset_maps = true;
  REQUIRE(hgp::run_eval(eval, &no_reset, &test, &error));
  INFO(hgp::format_prediction_table(ours) << hgp::format_prediction_table(no_reset));
  CHECK(no_reset.details["reset_maps"].is_string());
  CHECK_FALSE(ours.details.contains("reset_maps"));
  // The slip: hgp's reset map puts a component near 5 m/s; without it no component gets past
  // the free motion's speed (< 2 m/s; the slipping mode's dynamics only decelerate), and the
  // slipping test trials cost it.
  double ours_fastest = -1e300, no_reset_fastest = -1e300;
  for (size_t t = 1; t < ours.runs[0].steps.size(); ++t) {
    ours_fastest = std::max(ours_fastest, fastest_component(ours.runs[0].steps[t], 0.01));
    no_reset_fastest = std::max(no_reset_fastest, fastest_component(no_reset.runs[0].steps[t], 0.01));
  }
  CHECK(ours_fastest > 3.0);
  CHECK(no_reset_fastest < 3.0);
  CHECK(no_reset.runs[0].scores.nll_mean() > ours.runs[0].scores.nll_mean() + 1.0);

  hgp::SwitchingGpBaselineOptions switching;
  switching.train_path = dir.path + "/D15_train.csv";
  switching.test_path = eval.test_path;
  switching.scenario_path = eval.scenario_path;
  switching.prediction.seed = seed;
  switching.dpgmm.seed = switching.gp.seed = switching.guard.seed = seed;
  switching.threads = 2;
  hgp::BaselineResult result;
  REQUIRE(hgp::run_switching_gp_baseline(switching, &result, &test, &error));
  INFO(hgp::format_prediction_table(result.report));
  CHECK(result.report.method == "switching-gp");
  const nlohmann::json& modes = result.report.details["switching_gp"]["modes"];
  REQUIRE(modes.size() >= 2);
  int used = 0;
  for (const nlohmann::json& m : modes) used += m["particle_step_fraction"].get<double>() > 0;
  CHECK(used >= 2);  // the guard switches particles between experts
  // Some particle slips: the slipping expert learned the jump to ~5 m/s.
  double fastest = 0;
  for (const Eigen::MatrixXd& particle : result.particles) fastest = std::max(fastest, particle.col(1).maxCoeff());
  CHECK(fastest > 3.0);
  // The same JSON keys as eval's.
  const nlohmann::json a = hgp::prediction_report_json(ours), b = hgp::prediction_report_json(result.report);
  for (auto it = a.begin(); it != a.end(); ++it) CHECK(b.contains(it.key()));
}
