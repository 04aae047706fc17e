// Tests of the warm-started refit (warm_start.hpp): mode matching and the guard grid against
// hand-worked answers, and a refit on unchanged sliding-mass data that must reproduce the cold
// model's modes and scores (within 0.1 nats) with less work: one DPGMM run, fewer GP objective
// evaluations and fewer guard grid points (counted, not timed).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "eval_runner.hpp"
#include "fit_pipeline.hpp"
#include "sliding_mass.hpp"
#include "temp_dir.hpp"
#include "warm_start.hpp"

namespace {

long gp_evaluations(const hgp::FitReport& report) {
  long total = 0;
  for (const auto* gps : {&report.mode_gps, &report.reset_gps})
    for (const hgp::TrainedGp& gp : *gps)
      for (const hgp::TrainedGpOutput& o : gp.outputs) total += o.evaluations;
  return total;
}

}  // namespace

TEST_CASE("match_modes: the old mode most of a new mode's rows started from", "[trainer][warm]") {
  // Rows:      0  1  2  3  4  5  6  7
  // old:       0  0  1  1  1  2  2  0
  // new:       0  0  0  1  1  2  2  3
  // new 0: old 0 twice, old 1 once -> 0; new 1 -> 1; new 2 -> 2; new 3 -> 0 (a split of old 0).
  CHECK(hgp::match_modes({0, 0, 1, 1, 1, 2, 2, 0}, {0, 0, 0, 1, 1, 2, 2, 3}, 3, 4) ==
        std::vector<int>{0, 1, 2, 0});
  // Ties go to the lower old mode; a new mode without rows matches nothing.
  CHECK(hgp::match_modes({1, 0}, {0, 0}, 2, 2) == std::vector<int>{0, -1});
}

TEST_CASE("the guard grid is the 3 x 3 around the recorded C and gamma", "[trainer][warm]") {
  hgp::WarmStart warm;
  hgp::GuardTrainOptions options;
  const std::vector<double> cold_c = options.log2_c;
  hgp::centre_guard_grid(warm, &options);  // nothing recorded: the cold grid
  CHECK(options.log2_c == cold_c);
  warm.guard_c = 4096;
  warm.guard_gamma = 0.00195312;  // 2^-9 to the provenance's six digits
  hgp::centre_guard_grid(warm, &options);
  CHECK(options.log2_c == std::vector<double>{11, 12, 13});
  CHECK(options.log2_gamma == std::vector<double>{-10, -9, -8});
  warm.guard_gamma = 0.3;  // not on the lattice: kept as it is
  hgp::centre_guard_grid(warm, &options);
  CHECK_THAT(options.log2_gamma[1], Catch::Matchers::WithinAbs(std::log2(0.3), 1e-12));
}

TEST_CASE("a warm refit on unchanged data reproduces the cold fit with less work", "[trainer][warm][e2e]") {
  const std::uint64_t seed = 3;
  const hgp::SlidingMassData data = hgp::generate_sliding_mass_data(hgp::SlidingMassParams(), seed);
  hgp_test::TempDir dir("hgp_warm");
  REQUIRE_FALSE(dir.path.empty());
  std::string error;
  REQUIRE(hgp::write_sliding_mass_data(data, dir.path, &error));
  const hgp::TrialSet train = hgp::to_trial_set(data.d15_train);
  hgp::FitOptions fit;
  fit.dpgmm.seed = fit.gp.seed = fit.guard.seed = seed;
  fit.dpgmm.threads = fit.gp.threads = fit.guard.threads = 2;
  hgp::ModelSpec cold_model, warm_model;
  hgp::FitReport cold, warm;
  REQUIRE(hgp::fit_hybrid_model(train, fit, &cold_model, &cold, &error));
  const std::string cold_path = dir.path + "/cold.hgp", warm_path = dir.path + "/warm.hgp";
  REQUIRE(hgp::save_model(cold_model, cold_path, &error));

  hgp::WarmStart start;
  REQUIRE(hgp::load_warm_start(cold_path, train, &start, &error));
  CHECK(start.n_modes == cold.n_modes);
  CHECK(start.guard_c == Approx(cold.guard.c).epsilon(1e-5));
  REQUIRE(int(start.row_labels.size()) == train.total_steps());
  fit.warm_start = &start;
  REQUIRE(hgp::fit_hybrid_model(train, fit, &warm_model, &warm, &error));
  REQUIRE(hgp::save_model(warm_model, warm_path, &error));
  INFO(hgp::format_fit_report(cold) << hgp::format_fit_report(warm));

  // The same modes (the DPGMM from the old guard's labels may move a few boundary rows), each
  // matched to itself, every learned GP warm.
  CHECK(warm.n_modes == cold.n_modes);
  CHECK(warm.n_transitions == cold.n_transitions);
  REQUIRE(warm.dpgmm.labels.size() == cold.dpgmm.labels.size());
  size_t agree = 0;
  for (size_t r = 0; r < warm.dpgmm.labels.size(); ++r) agree += warm.dpgmm.labels[r] == cold.dpgmm.labels[r];
  CHECK(agree >= size_t(0.99 * double(cold.dpgmm.labels.size())));
  REQUIRE(int(warm.warm_mode_match.size()) == warm.n_modes);
  for (int j = 0; j < warm.n_modes; ++j) CHECK(warm.warm_mode_match[size_t(j)] == j);
  size_t learned = 0;
  for (const hgp::TrainedGp& g : warm.mode_gps) learned += !g.outputs.empty();
  for (const hgp::TrainedGp& g : warm.reset_gps) learned += !g.outputs.empty();
  CHECK(size_t(warm.warm_gps) == learned);
  // Less work: one DPGMM run, fewer GP evaluations, fewer guard grid points.
  CHECK(warm.dpgmm.runs.size() == 1);
  CHECK(cold.dpgmm.runs.size() == 3);
  CHECK(gp_evaluations(warm) < gp_evaluations(cold) / 2);
  CHECK(warm.guard.grid.size() < cold.guard.grid.size());
  // A guard as good in cross-validation (its grid holds the old C and gamma), and mode GPs as
  // likely per training pair (the modes' pairs can differ by the few moved rows).
  CHECK(warm.guard.cv_accuracy >= cold.guard.cv_accuracy - 0.005);
  for (int j = 0; j < warm.n_modes; ++j)
    for (size_t d = 0; d < warm.mode_gps[size_t(j)].outputs.size(); ++d) {
      const double n_warm = warm.mode_gps[size_t(j)].n, n_cold = cold.mode_gps[size_t(j)].n;
      CHECK(warm.mode_gps[size_t(j)].outputs[d].nlml / n_warm <=
            cold.mode_gps[size_t(j)].outputs[d].nlml / n_cold + 0.05);
    }

  // The same scores within 0.1 nats.
  hgp::EvalOptions eval;
  eval.test_path = dir.path + "/D15_test.csv";
  eval.scenario_path = dir.path + "/scenario.json";
  eval.mc_samples = 1000;
  eval.seed = seed;
  hgp::PredictionReport cold_scores, warm_scores;
  hgp::TrialSet test;
  eval.model_path = cold_path;
  REQUIRE(hgp::run_eval(eval, &cold_scores, &test, &error));
  eval.model_path = warm_path;
  REQUIRE(hgp::run_eval(eval, &warm_scores, &test, &error));
  INFO(hgp::format_prediction_table(cold_scores) << hgp::format_prediction_table(warm_scores));
  CHECK(std::fabs(warm_scores.pooled().nll_mean() - cold_scores.pooled().nll_mean()) < 0.1);
  CHECK(std::fabs(warm_scores.pooled().rmse() - cold_scores.pooled().rmse()) < 0.02);
}

TEST_CASE("an unreadable warm-start model is refused in one line", "[trainer][warm]") {
  const hgp::SlidingMassData data = hgp::generate_sliding_mass_data(hgp::SlidingMassParams(), 1);
  hgp::TrialSet train = hgp::to_trial_set(data.d15_train);
  hgp::WarmStart start;
  std::string error;
  CHECK_FALSE(hgp::load_warm_start("/nonexistent/model.hgp", train, &start, &error));
  CHECK(error.find("--warm-start") == 0);
}
