// Tests of transition_table: exact counts on a hand-written label sequence, the initial-mode
// prior, the rare-transition rule and its fixed hyperparameters, bad labels.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "transition_table.hpp"

using hgp::ResetFit;
using hgp::StepRef;
using hgp::TransitionTable;
using hgp::TransitionTableOptions;

namespace {

// trial 0: 0 0 0 1 1 2 2 2    pairs 00 00 01 11 12 22 22
// trial 1: 0 0 1 1 1 1        pairs 00 01 11 11 11
// trial 2: 1 1 2 0            pairs 11 12 20
// trial 3: 2                  no pairs (counts for p(z0) only)
const std::vector<std::vector<int32_t>> kLabels = {
    {0, 0, 0, 1, 1, 2, 2, 2}, {0, 0, 1, 1, 1, 1}, {1, 1, 2, 0}, {2}};

std::vector<std::pair<int32_t, int32_t>> trial_steps(const std::vector<StepRef>& refs) {
  std::vector<std::pair<int32_t, int32_t>> out;
  for (const StepRef& r : refs) out.emplace_back(r.trial, r.t);
  return out;
}

using Steps = std::vector<std::pair<int32_t, int32_t>>;

// States and actions for kLabels' trials (n_x = 2, n_u = 1), all distinct.
hgp::TrialSet make_trials(bool constant_action) {
  hgp::TrialSet set;
  set.n_x = 2;
  set.n_u = 1;
  for (size_t k = 0; k < kLabels.size(); ++k) {
    const int steps = int(kLabels[k].size());
    hgp::Trial trial;
    trial.id = int64_t(100 + k);
    trial.X.resize(steps, 2);
    trial.U.resize(steps, 1);
    trial.F.resize(steps, 0);
    for (int t = 0; t < steps; ++t) {
      trial.X(t, 0) = 1.0 + double(k) + 0.1 * t * t;
      trial.X(t, 1) = -2.0 * t + 0.3 * double(k);
      trial.U(t, 0) = constant_action ? 3.0 : 0.5 * t - double(k);
    }
    set.trials.push_back(trial);
  }
  return set;
}

double population_std(const std::vector<double>& v) {
  double mean = 0;
  for (double x : v) mean += x;
  mean /= double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / double(v.size()));
}

}  // namespace

TEST_CASE("transition table: exact counts on a hand-written label sequence",
          "[trainer][transitions]") {
  TransitionTable table;
  std::string error;
  REQUIRE(hgp::build_transition_table(kLabels, 0, TransitionTableOptions{}, &table, &error));
  CHECK(table.n_modes == 3);
  CHECK(table.n_trials == 4);
  CHECK(table.n_pairs == 15);
  CHECK(table.mode_steps == std::vector<int32_t>{6, 8, 5});

  CHECK(trial_steps(table.self_pairs[0]) == Steps{{0, 0}, {0, 1}, {1, 0}});
  CHECK(trial_steps(table.self_pairs[1]) == Steps{{0, 3}, {1, 2}, {1, 3}, {1, 4}, {2, 0}});
  CHECK(trial_steps(table.self_pairs[2]) == Steps{{0, 5}, {0, 6}});

  REQUIRE(table.transitions.size() == 3);
  const auto& t01 = table.transitions[0];
  const auto& t12 = table.transitions[1];
  const auto& t20 = table.transitions[2];
  CHECK((t01.from == 0 && t01.to == 1 && t01.count == 2));
  CHECK((t12.from == 1 && t12.to == 2 && t12.count == 2));
  CHECK((t20.from == 2 && t20.to == 0 && t20.count == 1));
  CHECK(trial_steps(t01.samples) == Steps{{0, 2}, {1, 1}});
  CHECK(trial_steps(t12.samples) == Steps{{0, 4}, {2, 1}});
  CHECK(trial_steps(t20.samples) == Steps{{2, 2}});
  // Rows count steps over the concatenated trials: trial 2 starts at row 8 + 6 = 14.
  CHECK(t20.samples[0].row == 16);
  CHECK(t12.samples[1].row == 15);

  CHECK(table.find(0, 1) == 0);
  CHECK(table.find(1, 2) == 1);
  CHECK(table.find(2, 0) == 2);
  CHECK(table.find(1, 0) == -1);
  CHECK(table.find(0, 0) == -1);  // self transitions are not in T
  CHECK(table.find(3, 0) == -1);
  CHECK(table.find(-1, 0) == -1);

  // The guard's pairs: every pair in data order, labelled with the next mode.
  REQUIRE(table.pairs.size() == 15);
  CHECK(table.next_mode == std::vector<int32_t>{0, 0, 1, 1, 2, 2, 2, 0, 1, 1, 1, 1, 1, 2, 0});
  for (size_t k = 0; k < table.pairs.size(); ++k) {
    const StepRef& r = table.pairs[k];
    CHECK(kLabels[r.trial][r.t + 1] == table.next_mode[k]);
  }

  CHECK(table.initial_mode_count == std::vector<int32_t>{2, 1, 1});
  CHECK(table.initial_mode_prob == std::vector<double>{0.5, 0.25, 0.25});

  // An explicit mode count larger than the labels used: unused modes are empty, not an error.
  TransitionTable wide;
  REQUIRE(hgp::build_transition_table(kLabels, 5, TransitionTableOptions{}, &wide, &error));
  CHECK(wide.n_modes == 5);
  CHECK(wide.self_pairs[4].empty());
  CHECK(wide.initial_mode_prob[4] == 0.0);
  CHECK(wide.find(2, 0) == 2);
}

TEST_CASE("transition table: rare transitions get fixed, data-derived reset hyperparameters",
          "[trainer][transitions]") {
  TransitionTableOptions options;
  options.min_learned_samples = 2;
  TransitionTable table;
  std::string error;
  REQUIRE(hgp::build_transition_table(kLabels, 3, options, &table, &error));
  CHECK(table.transitions[0].fit == ResetFit::kLearned);  // 0 -> 1, 2 samples
  CHECK(table.transitions[1].fit == ResetFit::kLearned);  // 1 -> 2, 2 samples
  CHECK(table.transitions[2].fit == ResetFit::kFixed);    // 2 -> 0, 1 sample
  CHECK(hgp::reset_fit_for_count(1, options) == ResetFit::kFixed);
  CHECK(hgp::reset_fit_for_count(2, options) == ResetFit::kLearned);
  CHECK(hgp::reset_fit_for_count(4, TransitionTableOptions{}) == ResetFit::kFixed);
  CHECK(hgp::reset_fit_for_count(5, TransitionTableOptions{}) == ResetFit::kLearned);
  const std::string text = hgp::describe_transition_table(table);
  CHECK(text.find("2 -> 0: 1 samples, reset map fixed") != std::string::npos);
  CHECK(text.find("0 -> 1: 2 samples, reset map learned") != std::string::npos);

  const hgp::TrialSet data = make_trials(false);
  const auto& X = [&](int k, int t, int d) { return data.trials[k].X(t, d); };
  const auto& U = [&](int k, int t) { return data.trials[k].U(t, 0); };

  SECTION("one sample: mean is the sample, spreads from the source mode") {
    hgp::FixedResetHyper h;
    REQUIRE(hgp::fixed_reset_hyperparameters(table, 2, data, options, &h, &error));
    REQUIRE(h.output_mean.size() == 2);
    REQUIRE(h.hyper.size() == 2);
    // Sample: trial 2, t = 2 -> next state X(2, 3).
    CHECK(h.output_mean[0] == X(2, 3, 0));
    CHECK(h.output_mean[1] == X(2, 3, 1));
    // Source mode 2 pairs: (0,5), (0,6) and the sample (2,2).
    const int source[3][2] = {{0, 5}, {0, 6}, {2, 2}};
    for (int i = 0; i < 3; ++i) {
      std::vector<double> values;
      for (const auto& s : source) values.push_back(i < 2 ? X(s[0], s[1], i) : U(s[0], s[1]));
      for (int d = 0; d < 2; ++d)
        CHECK(h.hyper[d].lengthscale[i] == Approx(population_std(values)).epsilon(1e-14));
    }
    for (int d = 0; d < 2; ++d) {
      std::vector<double> next;
      for (const auto& s : source) next.push_back(X(s[0], s[1] + 1, d));
      const double var = population_std(next) * population_std(next);
      CHECK(h.hyper[d].signal_var == Approx(var).epsilon(1e-12));
      CHECK(h.hyper[d].noise_var == Approx(1e-2 * var).epsilon(1e-12));
    }
  }

  SECTION("two samples: signal variance is the samples' unbiased variance") {
    hgp::FixedResetHyper h;
    REQUIRE(hgp::fixed_reset_hyperparameters(table, 0, data, options, &h, &error));
    // 0 -> 1 samples: (0, 2) -> X(0, 3) and (1, 1) -> X(1, 2).
    for (int d = 0; d < 2; ++d) {
      const double a = X(0, 3, d), b = X(1, 2, d);
      CHECK(h.output_mean[d] == Approx(0.5 * (a + b)).epsilon(1e-15));
      CHECK(h.hyper[d].signal_var == Approx(0.5 * (a - b) * (a - b)).epsilon(1e-12));
      CHECK(h.hyper[d].noise_var > 0);
    }
  }

  SECTION("an input constant everywhere gets lengthscale 1") {
    const hgp::TrialSet flat = make_trials(true);
    hgp::FixedResetHyper h;
    REQUIRE(hgp::fixed_reset_hyperparameters(table, 2, flat, options, &h, &error));
    CHECK(h.hyper[0].lengthscale[2] == 1.0);
    CHECK(h.hyper[0].lengthscale[0] > 0);
  }

  SECTION("mismatched data is refused") {
    hgp::TrialSet short_set = data;
    short_set.trials.pop_back();
    hgp::FixedResetHyper h;
    CHECK_FALSE(hgp::fixed_reset_hyperparameters(table, 2, short_set, options, &h, &error));
    CHECK_FALSE(hgp::fixed_reset_hyperparameters(table, 3, data, options, &h, &error));
  }
}

TEST_CASE("transition table: gather_pairs lays out inputs and targets for the GP builder",
          "[trainer][transitions]") {
  TransitionTable table;
  std::string error;
  REQUIRE(hgp::build_transition_table(kLabels, 0, TransitionTableOptions{}, &table, &error));
  const hgp::TrialSet data = make_trials(false);
  std::vector<double> inputs, next;
  hgp::gather_pairs(data, table.transitions[0].samples, &inputs, &next);  // (0,2), (1,1)
  REQUIRE(inputs.size() == 6);
  REQUIRE(next.size() == 4);
  CHECK(inputs[0] == data.trials[0].X(2, 0));
  CHECK(inputs[1] == data.trials[0].X(2, 1));
  CHECK(inputs[2] == data.trials[0].U(2, 0));
  CHECK(inputs[3] == data.trials[1].X(1, 0));
  // next is (n x n_x) column-major: column d holds output d of every pair.
  CHECK(next[0] == data.trials[0].X(3, 0));
  CHECK(next[1] == data.trials[1].X(2, 0));
  CHECK(next[2] == data.trials[0].X(3, 1));
  CHECK(next[3] == data.trials[1].X(2, 1));
}

TEST_CASE("transition table: bad labels are refused with a reason", "[trainer][transitions]") {
  TransitionTable table;
  std::string error;
  CHECK_FALSE(hgp::build_transition_table({}, 0, TransitionTableOptions{}, &table, &error));
  CHECK_FALSE(hgp::build_transition_table({{0, 1}, {}}, 0, TransitionTableOptions{}, &table, &error));
  CHECK(error.find("trial 1") != std::string::npos);
  CHECK_FALSE(hgp::build_transition_table({{0, -1}}, 0, TransitionTableOptions{}, &table, &error));
  CHECK_FALSE(hgp::build_transition_table({{0, 3}}, 3, TransitionTableOptions{}, &table, &error));
  CHECK(error.find("outside [0, 3)") != std::string::npos);
}
