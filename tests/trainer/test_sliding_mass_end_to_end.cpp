// End to end on the sliding mass (issue 4, point 6): simulate D15 with the sim library, fit the
// hybrid model with the pipeline (Algorithm 1, default options), save it, run `hgp-train eval`'s
// runner on the test trials (Algorithm 2 through the runtime, 1000 MC guard samples) and check
// the metrics against bounds calibrated from real runs, and the predicted final slip weight
// against the training data's slip frequency (and the simulator's true slip probability).
//
// Calibration: the same pipeline on data seeds 1-6 (Release, default fit options, 1000 samples):
//   seed                1      2      3      4      5      6
//   NLL mean         -6.91  -5.55  -6.44  -5.74  -6.67  -6.61      (GP baseline: > -0.2)
//   RMSE              0.60   0.87   0.75   0.90   0.71   0.76      (1 to 3 of 5 test trials slip)
//   final slip weight 0.39   0.40   0.47   0.45   0.36   0.38
//   train slip freq.  0.53   0.33   0.47   0.87   0.40   0.47
// The bounds cover every seed with a margin; the MC seed moves the NLL by ~0.01. RMSE is
// dominated by the test trials that slip (the most likely component follows those that stick),
// so it depends on how many of the 5 do. The slip weight follows the guard's hazard, i.e. the
// simulator's true slip probability (~0.42), not the training sample's frequency: seed 4's 13 of
// 15 slips is a 3-sigma draw of a binomial(15, 0.42) and misses the 0.2 criterion with a model
// that is right. The test runs seed 3 and checks both.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <random>
#include <string>

#include "eval_runner.hpp"
#include "fit_pipeline.hpp"
#include "sliding_mass.hpp"
#include "temp_dir.hpp"

TEST_CASE("sliding mass D15: simulate, fit, eval within calibrated bounds", "[trainer][e2e]") {
  const std::uint64_t seed = 3;
  const hgp::SlidingMassParams params;
  const hgp::SlidingMassData data = hgp::generate_sliding_mass_data(params, seed);
  hgp_test::TempDir dir("hgp_e2e");
  REQUIRE_FALSE(dir.path.empty());
  std::string error;
  REQUIRE(hgp::write_sliding_mass_data(data, dir.path, &error));

  hgp::FitOptions fit;
  fit.dpgmm.seed = seed;
  fit.dpgmm.threads = 2;
  fit.gp.seed = seed;
  fit.gp.threads = 2;
  fit.guard.seed = seed;
  fit.guard.threads = 2;
  hgp::ModelSpec model;
  hgp::FitReport report;
  const hgp::TrialSet train = hgp::to_trial_set(data.d15_train);
  REQUIRE(hgp::fit_hybrid_model(train, fit, &model, &report, &error));
  INFO(hgp::format_fit_report(report));
  const std::string model_path = dir.path + "/d15.hgp";
  REQUIRE(hgp::save_model(model, model_path, &error));

  hgp::EvalOptions eval;
  eval.model_path = model_path;
  eval.test_path = dir.path + "/D15_test.csv";
  eval.scenario_path = dir.path + "/scenario.json";
  eval.mc_samples = 1000;
  eval.seed = seed;
  hgp::PredictionReport prediction;
  hgp::TrialSet test;
  REQUIRE(hgp::run_eval(eval, &prediction, &test, &error));
  INFO(hgp::format_prediction_table(prediction));
  REQUIRE(prediction.runs.size() == 1);
  const hgp::PredictionScores& s = prediction.runs[0].scores;
  CHECK(s.nll_full.allFinite());
  CHECK(s.floored_densities == 0);
  CHECK(s.nll_mean() > -7.5);
  CHECK(s.nll_mean() < -5.0);
  CHECK(s.nll_diag_mean() > -7.5);
  CHECK(s.nll_diag_mean() < -5.0);
  CHECK(s.rmse() > 0.5);
  CHECK(s.rmse() < 0.95);

  // The slip weight at the final step: components whose mean position is past the sticky point
  // (slipping or at rest after a slip; a stuck block sits at sticky_position).
  const hgp::GaussianMixture& last = prediction.runs[0].steps.back();
  double slip_weight = 0;
  for (int k = 0; k < last.size(); ++k)
    if (last.mean[k][0] > params.sticky_position + 0.2) slip_weight += last.weight[k];
  const double slip_frequency = double(data.d15_train.slips()) / data.d15_train.size();
  // The simulator's slip probability from many trials of its own (independent of the model).
  std::mt19937_64 rng(12345);
  int slips = 0;
  const int draws = 2000;
  for (int i = 0; i < draws; ++i) slips += hgp::simulate_sliding_mass_trial(params, rng).slipped();
  const double slip_probability = double(slips) / draws;
  INFO("predicted final slip weight " << slip_weight << ", training slip frequency " << slip_frequency
                                      << ", simulator slip probability " << slip_probability);
  CHECK(std::abs(slip_weight - slip_frequency) <= 0.2);
  CHECK(std::abs(slip_weight - slip_probability) <= 0.1);

  // hgpd's cheapest degradation (the authors' centre-point GP variance): a different
  // prediction, still in the same calibrated band on this seed.
  eval.variance_at_centre = true;
  hgp::PredictionReport centre;
  REQUIRE(hgp::run_eval(eval, &centre, &test, &error));
  INFO(hgp::format_prediction_table(centre));
  CHECK(centre.details["gp_variance"] == "centre point");
  CHECK(prediction.details["gp_variance"] == "sigma points");
  const hgp::PredictionScores& c = centre.runs[0].scores;
  CHECK(c.nll_full.allFinite());
  CHECK(c.nll_mean() != s.nll_mean());
  CHECK(c.nll_mean() > -7.5);
  CHECK(c.nll_mean() < -4.5);

  // A deadline far away with pacing on: nothing paced, the same scores; a deadline that
  // cannot be met is an error that says so, paced or not (no short rollout is scored).
  eval.variance_at_centre = false;
  eval.deadline_ms = 1e5;
  eval.pace_min_mc_samples = 32;
  hgp::PredictionReport far;
  REQUIRE(hgp::run_eval(eval, &far, &test, &error));
  CHECK(far.details["rollouts"][0]["paced_at_step"] == 0);
  CHECK(far.runs[0].scores.nll_mean() == s.nll_mean());
  eval.deadline_ms = 1e-3;
  hgp::PredictionReport late;
  CHECK_FALSE(hgp::run_eval(eval, &late, &test, &error));
  CHECK(error.find("deadline of 0.001 ms reached after") != std::string::npos);
  CHECK(error.find("although paced") != std::string::npos);
  eval.pace_min_mc_samples = 0;
  CHECK_FALSE(hgp::run_eval(eval, &late, &test, &error));
  CHECK(error.find("although paced") == std::string::npos);
}
