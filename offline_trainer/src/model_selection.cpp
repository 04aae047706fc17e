// model_selection.cpp - K_max and inducing points by held-out rollout NLL (model_selection.hpp).
#include "model_selection.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>

#include "elapsed_time.hpp"
#include "eval_runner.hpp"
#include "model_spec.hpp"
#include "parallel_for.hpp"
#include "seed_mix.hpp"

namespace hgp {
namespace {

TrialSet subset(const TrialSet& data, const std::vector<int>& trials) {
  TrialSet out;
  out.n_x = data.n_x;
  out.n_u = data.n_u;
  out.n_f = data.n_f;
  for (int i : trials) out.trials.push_back(data.trials[size_t(i)]);
  return out;
}

std::vector<int> complement(int n_trials, const std::vector<int>& held_out) {
  std::vector<int> rest;
  for (int i = 0; i < n_trials; ++i)
    if (std::find(held_out.begin(), held_out.end(), i) == held_out.end()) rest.push_back(i);
  return rest;
}

std::string join(const std::vector<int>& values) {
  std::string s;
  for (size_t i = 0; i < values.size(); ++i) s += (i ? " " : "") + std::to_string(values[i]);
  return s;
}

void summarise(SelectionCandidate* c) {
  const double n = double(c->fold_nll.size());
  c->nll_mean = std::accumulate(c->fold_nll.begin(), c->fold_nll.end(), 0.0) / n;
  c->rmse_mean = std::accumulate(c->fold_rmse.begin(), c->fold_rmse.end(), 0.0) / n;
  double ss = 0;
  for (double v : c->fold_nll) ss += (v - c->nll_mean) * (v - c->nll_mean);
  c->nll_std = c->fold_nll.size() > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
}

}  // namespace

bool make_trial_folds(int n_trials, int folds, uint64_t seed, std::vector<std::vector<int>>* out,
                      std::string* error) {
  if (folds < 2) {
    *error = "model selection needs at least 2 folds, got " + std::to_string(folds);
    return false;
  }
  // Two trials per fold: each fold holds out at least one and trains on at least two.
  if (n_trials < 2 * folds) {
    *error = "model selection with " + std::to_string(folds) + " folds needs at least " + std::to_string(2 * folds) +
             " trials (2 per fold), the data have " + std::to_string(n_trials);
    return false;
  }
  std::vector<int> order(static_cast<size_t>(n_trials));
  std::iota(order.begin(), order.end(), 0);
  uint64_t state = seed;
  for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[splitmix64(&state) % (i + 1)]);
  out->assign(size_t(folds), {});
  for (size_t i = 0; i < order.size(); ++i) (*out)[i % size_t(folds)].push_back(order[i]);
  for (std::vector<int>& fold : *out) std::sort(fold.begin(), fold.end());
  return true;
}

bool select_fit_settings(const TrialSet& data, const Scenario& scenario, const FitOptions& base,
                         const SelectionOptions& options, SelectionReport* report, std::string* error,
                         const FitProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  if (!validate_trial_set(data, error) || !check_trainable_values(data, error)) return false;
  if (scenario.n_x != data.n_x || scenario.n_u != data.n_u) {
    *error = "the scenario's n_x " + std::to_string(scenario.n_x) + " n_u " + std::to_string(scenario.n_u) +
             " differ from the data's n_x " + std::to_string(data.n_x) + " n_u " + std::to_string(data.n_u);
    return false;
  }
  SelectionReport r;
  if (!make_trial_folds(int(data.trials.size()), options.folds, options.seed, &r.folds, error)) return false;
  // A held-out trial is scored at steps 1..horizon, so it needs horizon + 1 rows.
  for (const Trial& trial : data.trials)
    if (trial.steps() < scenario.horizon + 1) {
      *error = "trial " + std::to_string(trial.id) + " has " + std::to_string(trial.steps()) +
               " steps; scoring the scenario's horizon " + std::to_string(scenario.horizon) + " needs " +
               std::to_string(scenario.horizon + 1);
      return false;
    }
  const int n_trials = int(data.trials.size());

  int min_training_rows = std::numeric_limits<int>::max();
  for (const std::vector<int>& fold : r.folds)
    min_training_rows = std::min(min_training_rows, subset(data, complement(n_trials, fold)).total_steps());
  std::vector<int> kmax_grid;
  for (int k : options.kmax_candidates)
    if (int64_t(k) * options.min_rows_per_component <= min_training_rows) kmax_grid.push_back(k);
  if (kmax_grid.empty() || options.inducing_candidates.empty()) {
    *error = "model selection: the smallest training fold has " + std::to_string(min_training_rows) +
             " rows, too few for K_max " + std::to_string(options.kmax_candidates.empty() ? 0 : options.kmax_candidates[0]) +
             " at " + std::to_string(options.min_rows_per_component) + " rows per component";
    return false;
  }
  for (int k : kmax_grid)
    for (int m : options.inducing_candidates) {
      SelectionCandidate c;
      c.kmax = k;
      c.inducing = m;
      r.candidates.push_back(c);
    }
  say("select: " + std::to_string(r.candidates.size()) + " candidates (K_max " + join(kmax_grid) + " x inducing " +
      join(options.inducing_candidates) + "), " + std::to_string(options.folds) + " folds of whole trials");

  EvalOptions eval;
  eval.mc_samples = options.mc_samples;
  eval.seed = options.seed;
  for (size_t f = 0; f < r.folds.size(); ++f) {
    const TrialSet held_out = subset(data, r.folds[f]);
    const TrialSet training = subset(data, complement(n_trials, r.folds[f]));
    say("select: fold " + std::to_string(f + 1) + "/" + std::to_string(r.folds.size()) + " holds out trials " +
        join(r.folds[f]) + " (by position in the file)");
    // Every candidate's model of this fold, as file bytes; empty when its fit failed.
    std::vector<std::vector<uint8_t>> models(r.candidates.size());
    std::vector<int> modes(r.candidates.size(), 0);
    for (size_t kc = 0; kc < kmax_grid.size(); ++kc) {
      FitOptions fit = base;
      fit.dpgmm.kmax = kmax_grid[kc];
      fit.warm_start = nullptr;
      FitReport fitted;  // modes, table and guard shared by this K_max's candidates
      SvmSpec guard;
      std::string why;
      const bool shared_ok = fit_modes(training, fit, &fitted, &why) &&
                             fit_guard(training, fit, fitted.table, &guard, &fitted.guard, nullptr, &why);
      for (size_t mc = 0; mc < options.inducing_candidates.size(); ++mc) {
        const size_t ci = kc * options.inducing_candidates.size() + mc;
        SelectionCandidate& c = r.candidates[ci];
        if (!c.ok) continue;
        fit.gp.max_inducing = c.inducing;
        FittedGps gps;
        ModelSpec model;
        if (shared_ok && fit_gps(training, fit, fitted.table, {}, &gps, &why)) {
          assemble_model(training, fit, fitted.table, gps.specs, fitted.guard, 0, &model);
          model.guard = guard;
          if (write_model(model, &models[ci], &why)) {
            modes[ci] = fitted.n_modes;
            continue;
          }
        }
        models[ci].clear();
        c.ok = false;
        c.failure = "fold " + std::to_string(f + 1) + " fit: " + why;
      }
    }
    // The rollouts are single-threaded and independent: one candidate per core.
    std::vector<PredictionReport> scored(r.candidates.size());
    std::vector<std::string> failures(r.candidates.size());
    parallel_for(r.candidates.size(), std::max(base.gp.threads, 1), [&](size_t ci, int) {
      if (models[ci].empty()) return;
      if (!run_eval_in_memory(models[ci], scenario, held_out, eval, &scored[ci], &failures[ci]) ||
          !check_report_finite(scored[ci], &failures[ci]))
        failures[ci] = failures[ci].empty() ? "not finite" : failures[ci];
    });
    for (size_t ci = 0; ci < r.candidates.size(); ++ci) {
      SelectionCandidate& c = r.candidates[ci];
      if (!c.ok) continue;
      if (!failures[ci].empty()) {
        c.ok = false;
        c.failure = "fold " + std::to_string(f + 1) + " rollout: " + failures[ci];
        continue;
      }
      const PredictionScores pooled = scored[ci].pooled();
      c.fold_nll.push_back(pooled.nll_mean());
      c.fold_rmse.push_back(pooled.rmse());
      c.fold_modes.push_back(modes[ci]);
      char line[160];
      std::snprintf(line, sizeof line, "select: fold %zu, K_max %d, inducing %d: %d modes, held-out NLL %.3f, RMSE %.4g",
                    f + 1, c.kmax, c.inducing, modes[ci], c.fold_nll.back(), c.fold_rmse.back());
      say(line);
    }
  }
  for (size_t ci = 0; ci < r.candidates.size(); ++ci) {
    SelectionCandidate& c = r.candidates[ci];
    if (!c.ok) {
      say("select: K_max " + std::to_string(c.kmax) + ", inducing " + std::to_string(c.inducing) +
          " left out: " + c.failure);
      continue;
    }
    summarise(&c);
    if (r.chosen < 0 || c.nll_mean < r.candidates[size_t(r.chosen)].nll_mean) r.chosen = int(ci);
  }
  if (r.chosen < 0) {
    *error = "model selection: every candidate failed (first: " + r.candidates[0].failure + ")";
    return false;
  }
  r.seconds = seconds_since(start);
  *report = std::move(r);
  return true;
}

std::string format_selection_report(const SelectionReport& r) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line,
                "selection: %zu folds of whole trials, score = held-out long-term NLL (mean over folds, std over "
                "folds)\n",
                r.folds.size());
  out << line;
  out << "  K_max  inducing  modes per fold  NLL mean   NLL std  RMSE mean\n";
  for (size_t ci = 0; ci < r.candidates.size(); ++ci) {
    const SelectionCandidate& c = r.candidates[ci];
    if (!c.ok) {
      std::snprintf(line, sizeof line, "  %5d  %8d  failed: %s\n", c.kmax, c.inducing, c.failure.c_str());
    } else {
      std::string modes;
      for (size_t f = 0; f < c.fold_modes.size(); ++f) modes += (f ? "," : "") + std::to_string(c.fold_modes[f]);
      std::snprintf(line, sizeof line, "  %5d  %8d  %-14s  %9.3f  %7.3f  %9.4g%s\n", c.kmax, c.inducing,
                    modes.c_str(), c.nll_mean, c.nll_std, c.rmse_mean, int(ci) == r.chosen ? "  <- chosen" : "");
    }
    out << line;
  }
  if (r.chosen >= 0) {
    const SelectionCandidate& c = r.candidates[size_t(r.chosen)];
    std::snprintf(line, sizeof line, "chosen: --kmax %d --inducing %d (search %.1f s)\n", c.kmax, c.inducing,
                  r.seconds);
    out << line;
  }
  return out.str();
}

std::string selection_provenance(const SelectionReport& r) {
  std::ostringstream out;
  char item[96];
  out << "selection: " << r.folds.size() << " folds of whole trials, held-out rollout NLL mean/sd per kmax/inducing:";
  for (const SelectionCandidate& c : r.candidates) {
    const char* comma = &c == &r.candidates.front() ? "" : ",";
    if (c.ok)
      std::snprintf(item, sizeof item, "%s %d/%d %.3f/%.3f", comma, c.kmax, c.inducing, c.nll_mean, c.nll_std);
    else
      std::snprintf(item, sizeof item, "%s %d/%d failed", comma, c.kmax, c.inducing);
    out << item;
  }
  if (r.chosen >= 0)
    out << "; chosen kmax " << r.candidates[size_t(r.chosen)].kmax << " inducing "
        << r.candidates[size_t(r.chosen)].inducing;
  return out.str();
}

}  // namespace hgp
