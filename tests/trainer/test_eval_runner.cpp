// eval's report (offline_trainer/src/eval_runner.cpp): scores that overflow are an error.
#include <catch2/catch.hpp>

#include <string>

#include "eval_runner.hpp"

TEST_CASE("a report whose NLL spread overflows is refused naming the score", "[trainer][eval]") {
  // 47f312b: x0_mean = 1e100 gave NLLs near 7e201 and "nll_std": null in the JSON, exit 0.
  hgp::PredictionReport report;
  hgp::PredictionRun run;
  run.scores.n_trials = 2;
  run.scores.horizon = 3;
  run.scores.n_x = 1;
  run.scores.nll_full = Eigen::MatrixXd::Constant(2, 3, 1.0);
  run.scores.nll_diag = Eigen::MatrixXd::Constant(2, 3, 1.0);
  run.scores.squared_error = Eigen::MatrixXd::Constant(2, 3, 0.5);
  report.runs.push_back(run);
  std::string error;
  CHECK(hgp::check_report_finite(report, &error));
  report.runs[0].scores.nll_full(1, 2) = 7.3e201;
  CHECK_FALSE(hgp::check_report_finite(report, &error));
  CHECK_THAT(error, Catch::Contains("nll_std is not finite") && Catch::Contains("x0_mean"));
}
