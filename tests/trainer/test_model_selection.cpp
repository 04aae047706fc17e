// Model selection (model_selection.hpp): the folds are disjoint sets of whole trials covering
// all of them, too few trials are refused with one line, and on a seeded synthetic system of
// two modes the held-out rollout NLL picks settings that find both modes, and ranks a model
// with one mode below them.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "model_inspect.hpp"
#include "model_selection.hpp"
#include "synthetic_model.hpp"

namespace {

// x in R, u ~ N(0, 1). Mode "rest" (x near 0): x' = 0.8 x + 0.1 u + noise. When u > 1.5 the
// state jumps to mode "raised" (x near 5), which it never leaves: x' = 5 + 0.8 (x - 5) + 0.1 u
// + noise. The modes are two separate blobs of states, and the guard can tell the switch from u.
hgp::TrialSet two_mode_trials(int n_trials, int steps, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  hgp::TrialSet set;
  set.n_x = 1;
  set.n_u = 1;
  for (int i = 0; i < n_trials; ++i) {
    hgp::Trial trial;
    trial.id = i;
    trial.X.resize(steps, 1);
    trial.U.resize(steps, 1);
    trial.F.resize(steps, 0);
    double x = 0.1 * normal(rng);
    bool raised = false;
    for (int t = 0; t < steps; ++t) {
      const double u = normal(rng);
      trial.X(t, 0) = x;
      trial.U(t, 0) = u;
      if (!raised && u > 1.5) {
        raised = true;
        x = 5.0 + 0.1 * x + 0.05 * normal(rng);
      } else {
        const double centre = raised ? 5.0 : 0.0;
        x = centre + 0.8 * (x - centre) + 0.1 * u + 0.05 * normal(rng);
      }
    }
    set.trials.push_back(std::move(trial));
  }
  return set;
}

hgp::Scenario two_mode_scenario(int horizon) {
  hgp::Scenario s;
  s.n_x = 1;
  s.n_u = 1;
  s.x0_mean = {0.0};
  s.x0_cov = {0.01};
  s.horizon = horizon;
  s.dt = 0.1;
  s.policy_steps = 1;
  s.K = {0.0};
  s.k = {0.0};
  s.S = {1.0};
  return s;
}

hgp::FitOptions two_core_options() {
  hgp::FitOptions options;
  options.dpgmm.threads = 2;
  options.gp.threads = 2;
  options.guard.threads = 2;
  return options;
}

}  // namespace

TEST_CASE("selection folds are disjoint sets of whole trials that cover every trial", "[selection]") {
  for (const int n_trials : {6, 10, 17}) {
    for (const int folds : {2, 3}) {
      std::vector<std::vector<int>> a, b, c;
      std::string error;
      REQUIRE(hgp::make_trial_folds(n_trials, folds, 1, &a, &error));
      REQUIRE(hgp::make_trial_folds(n_trials, folds, 1, &b, &error));
      REQUIRE(hgp::make_trial_folds(n_trials, folds, 2, &c, &error));
      CHECK(a == b);  // seeded
      CHECK(a != c);  // and the seed matters
      REQUIRE(a.size() == size_t(folds));
      std::vector<int> seen;
      for (const std::vector<int>& fold : a) {
        // Sizes differ by at most one: every training part keeps most of the data.
        CHECK(int(fold.size()) >= n_trials / folds);
        CHECK(int(fold.size()) <= (n_trials + folds - 1) / folds);
        seen.insert(seen.end(), fold.begin(), fold.end());
      }
      std::sort(seen.begin(), seen.end());
      std::vector<int> all(static_cast<size_t>(n_trials));
      for (int i = 0; i < n_trials; ++i) all[size_t(i)] = i;
      CHECK(seen == all);  // each trial in exactly one fold
    }
  }
  // The search holds out the same folds, and whole trials: every held-out index is a trial.
  const hgp::TrialSet data = two_mode_trials(8, 22, 5);
  hgp::SelectionOptions options;
  options.kmax_candidates = {2};
  options.inducing_candidates = {16};
  options.folds = 2;
  hgp::SelectionReport report;
  std::string error;
  REQUIRE(hgp::select_fit_settings(data, two_mode_scenario(20), two_core_options(), options, &report, &error));
  std::vector<std::vector<int>> expected;
  REQUIRE(hgp::make_trial_folds(8, 2, options.seed, &expected, &error));
  CHECK(report.folds == expected);
  REQUIRE(report.candidates.size() == 1);
  CHECK(report.candidates[0].fold_nll.size() == 2);
}

TEST_CASE("selection refuses too few trials and too short trials with one line", "[selection]") {
  std::vector<std::vector<int>> folds;
  std::string error;
  CHECK_FALSE(hgp::make_trial_folds(5, 3, 1, &folds, &error));
  CHECK(error.find("at least 6 trials") != std::string::npos);
  CHECK(error.find('\n') == std::string::npos);
  CHECK(hgp::make_trial_folds(6, 3, 1, &folds, &error));
  CHECK_FALSE(hgp::make_trial_folds(6, 1, 1, &folds, &error));

  hgp::SelectionReport report;
  error.clear();
  CHECK_FALSE(hgp::select_fit_settings(two_mode_trials(5, 22, 1), two_mode_scenario(20), two_core_options(),
                                       hgp::SelectionOptions(), &report, &error));
  CHECK(error.find("at least 6 trials") != std::string::npos);
  CHECK(error.find('\n') == std::string::npos);

  error.clear();  // a held-out trial must cover the scenario's horizon
  CHECK_FALSE(hgp::select_fit_settings(two_mode_trials(9, 15, 1), two_mode_scenario(20), two_core_options(),
                                       hgp::SelectionOptions(), &report, &error));
  CHECK(error.find("needs 21") != std::string::npos);
  CHECK(error.find('\n') == std::string::npos);
}

TEST_CASE("selection on a two-mode system finds two modes", "[selection]") {
  const hgp::TrialSet data = two_mode_trials(12, 30, 7);
  const hgp::Scenario scenario = two_mode_scenario(25);
  // The default grid with K_max = 1 added: a one-mode model is a candidate the score must reject.
  hgp::SelectionOptions options;
  options.kmax_candidates.insert(options.kmax_candidates.begin(), 1);
  hgp::SelectionReport report;
  std::string error;
  REQUIRE(hgp::select_fit_settings(data, scenario, two_core_options(), options, &report, &error));
  INFO(hgp::format_selection_report(report));
  REQUIRE(report.candidates.size() == 4 * options.inducing_candidates.size());
  REQUIRE(report.chosen >= 0);
  const hgp::SelectionCandidate& chosen = report.candidates[size_t(report.chosen)];
  double best_one_mode = 1e300;
  for (const hgp::SelectionCandidate& c : report.candidates) {
    REQUIRE(c.ok);
    CHECK(chosen.nll_mean <= c.nll_mean);
    if (c.kmax == 1) {
      CHECK(c.fold_modes == std::vector<int>{1, 1, 1});
      best_one_mode = std::min(best_one_mode, c.nll_mean);
    }
  }
  // Every fold's model of the chosen settings has the two modes, and so has the final fit.
  for (int modes : chosen.fold_modes) CHECK(modes == 2);
  // One mode cannot carry the jump: the score ranks it well below.
  CHECK(best_one_mode > chosen.nll_mean + 1.0);
  hgp::FitOptions fit_options = two_core_options();
  fit_options.dpgmm.kmax = chosen.kmax;
  fit_options.gp.max_inducing = chosen.inducing;
  hgp::ModelSpec model;
  hgp::FitReport fit;
  REQUIRE(hgp::fit_hybrid_model(data, fit_options, &model, &fit, &error));
  CHECK(fit.n_modes == 2);
}

TEST_CASE("every candidate's score and the choice reach the provenance and inspect", "[selection]") {
  const hgp::TrialSet data = two_mode_trials(6, 22, 3);
  hgp::SelectionOptions options;
  options.kmax_candidates = {2, 4};
  options.inducing_candidates = {8, 16};
  hgp::SelectionReport report;
  std::string error;
  REQUIRE(hgp::select_fit_settings(data, two_mode_scenario(20), two_core_options(), options, &report, &error));
  REQUIRE(report.candidates.size() == 4);

  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 1, sizes.n_u = 1, sizes.n_modes = 2, sizes.n_transitions = 1, sizes.n_inducing = 4, sizes.n_sv = 8;
  hgp::ModelSpec spec = hgp_test::synthetic_model(sizes, 2);
  spec.provenance = "hgp-train test; " + hgp::selection_provenance(report);
  const std::string path = "/tmp/hgp_test_selection_" + std::to_string(getpid()) + ".hgp";
  std::string text;
  REQUIRE(hgp::save_model(spec, path, &error));
  REQUIRE(hgp::inspect_model_file(path, &text, &error));
  std::remove(path.c_str());
  INFO(text);
  CHECK_THAT(text, Catch::Contains("selection (fit --select): 3 folds of whole trials"));
  for (const hgp::SelectionCandidate& c : report.candidates) {
    char line[96];
    std::snprintf(line, sizeof line, "\n  %d/%d %.3f/%.3f\n", c.kmax, c.inducing, c.nll_mean, c.nll_std);
    CHECK_THAT(text, Catch::Contains(line));
  }
  const hgp::SelectionCandidate& chosen = report.candidates[size_t(report.chosen)];
  CHECK_THAT(text, Catch::Contains("\n  chosen kmax " + std::to_string(chosen.kmax) + " inducing " +
                                   std::to_string(chosen.inducing) + "\n"));
}
