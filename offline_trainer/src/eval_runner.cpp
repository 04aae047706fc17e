// eval_runner.cpp - hgp's long-term prediction of the test trials, the shared report (JSON,
// table) and the Fig. 4a plot.
#include "eval_runner.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>

#include "crc32.hpp"
#include "elapsed_time.hpp"
#include "hgp/clock.hpp"
#include "hgp/hgp.h"
#include "input_file.hpp"
#include "output_file.hpp"
#include "plot_script.hpp"

namespace hgp {
namespace {

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) rows.push_back(vector_json(m.row(r).transpose()));
  return rows;
}

nlohmann::json mixture_json(const GaussianMixture& mix) {
  nlohmann::json components = nlohmann::json::array();
  for (int k = 0; k < mix.size(); ++k)
    components.push_back({{"mode", mix.mode[k]},
                          {"weight", mix.weight[k]},
                          {"mean", vector_json(mix.mean[k])},
                          {"cov", matrix_json(mix.cov[k])}});
  return components;
}

nlohmann::json scores_json(const PredictionScores& s, const CalibrationScores& c) {
  return {{"nll_mean", s.nll_mean()},         {"nll_std", s.nll_std()},
          {"nll_median", s.nll_median()},     {"nll_diag_mean", s.nll_diag_mean()},
          {"nll_diag_std", s.nll_diag_std()}, {"rmse", s.rmse()},
          {"coverage_2sigma", c.coverage(1)}, {"crps_mean", c.crps_mean()}};
}

struct ModelCloser {
  void operator()(hgp_model* m) const { hgp_model_free(m); }
};
struct WorkspaceCloser {
  void operator()(hgp_workspace* w) const { hgp_workspace_free(w); }
};

}  // namespace

PredictionScores PredictionReport::pooled() const {
  PredictionScores p;
  if (runs.empty()) return p;
  const PredictionScores& first = runs[0].scores;
  p.n_trials = first.n_trials;
  p.n_x = first.n_x;
  p.horizon = first.horizon * static_cast<int>(runs.size());
  p.nll_full.resize(p.n_trials, p.horizon);
  p.nll_diag.resize(p.n_trials, p.horizon);
  p.squared_error.resize(p.n_trials, p.horizon);
  for (size_t r = 0; r < runs.size(); ++r) {
    const PredictionScores& s = runs[r].scores;
    const int at = static_cast<int>(r) * first.horizon;
    p.nll_full.middleCols(at, first.horizon) = s.nll_full;
    p.nll_diag.middleCols(at, first.horizon) = s.nll_diag;
    p.squared_error.middleCols(at, first.horizon) = s.squared_error;
    p.covariance_repairs += s.covariance_repairs;
    p.floored_densities += s.floored_densities;
  }
  return p;
}

CalibrationScores PredictionReport::pooled_calibration() const {
  std::vector<const CalibrationScores*> parts;
  for (const PredictionRun& run : runs) parts.push_back(&run.calibration);
  return pool_calibration(parts);
}

nlohmann::json prediction_report_json(const PredictionReport& report) {
  const PredictionScores all = report.pooled();
  const CalibrationScores calibration = report.pooled_calibration();
  nlohmann::json doc;
  doc["method"] = report.method;
  doc["model"] = {{"path", report.model_path}, {"checksum", report.model_checksum}};
  doc["test"] = {{"path", report.test_path}, {"n_trials", report.n_trials}};
  doc["scenario"] = {{"path", report.scenario_path},
                     {"horizon", report.horizon},
                     {"dt", report.dt},
                     {"n_x", report.n_x}};
  doc["metric_definitions"] = {
      {"headline", "nll_mean: NLL with full covariances"},
      {"nll", "-log sum_k w_tk N(x_t; mu_tk, Sigma_tk) per test trial and step t = 1..H (log-sum-exp); "
              "mean and population std over trials, steps and seeds"},
      {"nll_diag", "the same with diag(Sigma_tk) (the authors' code)"},
      {"rmse", "sqrt(mean over seeds, trials, steps t = 1..H and state dims of (mu_t* - x_t)^2), "
               "mu_t* the mean of the highest-weight component"},
      {"prediction", "one prediction from the scenario's p(x0), policy and horizon, scored against "
                     "every test trial"}};
  doc["metric_definitions"]["nll_median"] = "median of the same -log p_t(x_t) values";
  doc["metric_definitions"]["calibration"] = "see calibration.definitions";
  const nlohmann::json pooled = scores_json(all, calibration);
  for (auto it = pooled.begin(); it != pooled.end(); ++it) doc[it.key()] = it.value();
  doc["calibration"] = calibration_json(calibration);
  doc["density_floor"] = nullptr;  // no density is floored
  doc["floored_densities"] = all.floored_densities;
  doc["covariance_repairs"] = all.covariance_repairs;
  nlohmann::json seeds = nlohmann::json::array(), per_seed = nlohmann::json::array();
  for (const PredictionRun& run : report.runs) {
    seeds.push_back(run.seed);
    nlohmann::json s = scores_json(run.scores, run.calibration);
    s["seed"] = run.seed;
    s["predict_seconds"] = run.predict_seconds;
    per_seed.push_back(s);
  }
  doc["seeds"] = seeds;
  doc["per_seed"] = per_seed;
  // Per-step arrays: pooled over trials and seeds (index 0 = step 1).
  const int H = report.horizon;
  Eigen::VectorXd nll_step = Eigen::VectorXd::Zero(H), diag_step = Eigen::VectorXd::Zero(H),
                  se_step = Eigen::VectorXd::Zero(H);
  for (const PredictionRun& run : report.runs) {
    nll_step += run.scores.nll_mean_per_step();
    diag_step += run.scores.nll_diag_mean_per_step();
    se_step += run.scores.squared_error.colwise().mean().transpose();
  }
  const double n_runs = std::max<size_t>(report.runs.size(), 1);
  nlohmann::json steps = nlohmann::json::array();
  for (int t = 1; t <= H; ++t) steps.push_back(t);
  nlohmann::json mixture = nlohmann::json::array();
  if (!report.runs.empty())
    for (const GaussianMixture& m : report.runs[0].steps) mixture.push_back(mixture_json(m));
  doc["per_step"] = {{"t", steps},
                     {"nll_mean", vector_json(nll_step / n_runs)},
                     {"nll_diag_mean", vector_json(diag_step / n_runs)},
                     {"rmse", vector_json((se_step / (n_runs * std::max(report.n_x, 1))).array().sqrt())},
                     {"mixture_seed", report.runs.empty() ? 0 : report.runs[0].seed},
                     {"mixture", mixture}};
  doc["timings"] = report.timings;
  doc["details"] = report.details;
  return doc;
}

std::string format_prediction_table(const PredictionReport& report) {
  const PredictionScores all = report.pooled();
  char line[256];
  std::string out;
  std::snprintf(line, sizeof line, "%s: %d test trials x %d steps, %zu seed%s\n", report.method.c_str(),
                report.n_trials, report.horizon, report.runs.size(), report.runs.size() == 1 ? "" : "s");
  out += line;
  out += "  seed            NLL (full)          NLL (diag)        RMSE\n";
  for (const PredictionRun& r : report.runs) {
    std::snprintf(line, sizeof line, "  %-8llu %9.3f +- %-8.3f %9.3f +- %-8.3f %8.4f\n",
                  static_cast<unsigned long long>(r.seed), r.scores.nll_mean(), r.scores.nll_std(),
                  r.scores.nll_diag_mean(), r.scores.nll_diag_std(), r.scores.rmse());
    out += line;
  }
  if (report.runs.size() > 1) {
    std::snprintf(line, sizeof line, "  %-8s %9.3f +- %-8.3f %9.3f +- %-8.3f %8.4f\n", "pooled",
                  all.nll_mean(), all.nll_std(), all.nll_diag_mean(), all.nll_diag_std(), all.rmse());
    out += line;
  }
  std::snprintf(line, sizeof line,
                "  headline: NLL with full covariances; densities floored: %d; covariance repairs: %d\n",
                all.floored_densities, all.covariance_repairs);
  out += line;
  const CalibrationScores cal = report.pooled_calibration();
  std::snprintf(line, sizeof line,
                "  NLL median %.3f; coverage of the 1/2/3-sigma intervals %.1f / %.1f / %.1f %% "
                "(nominal 68.3 / 95.4 / 99.7); CRPS %.4g\n",
                all.nll_median(), 100 * cal.coverage(0), 100 * cal.coverage(1), 100 * cal.coverage(2),
                cal.crps_mean());
  out += line;
  if (report.n_x <= 4)
    for (int d = 0; d < report.n_x; ++d) {
      std::snprintf(line, sizeof line, "    x%d: coverage %.1f / %.1f / %.1f %%, CRPS %.4g\n", d,
                    100 * cal.coverage(0, d), 100 * cal.coverage(1, d), 100 * cal.coverage(2, d),
                    cal.crps_mean(d));
      out += line;
    }
  out += "  PIT histogram (10 bins, %):";
  for (double f : cal.pit_histogram(10)) {
    std::snprintf(line, sizeof line, " %.1f", 100 * f);
    out += line;
  }
  out += "\n";
  return out;
}

bool check_report_finite(const PredictionReport& report, std::string* error) {
  const PredictionScores all = report.pooled();
  const std::pair<const char*, double> scores[] = {{"nll_mean", all.nll_mean()}, {"nll_std", all.nll_std()},
                                                   {"nll_diag_mean", all.nll_diag_mean()},
                                                   {"nll_diag_std", all.nll_diag_std()}, {"rmse", all.rmse()}};
  for (const auto& [name, value] : scores)
    if (!std::isfinite(value)) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "%s is not finite (nll_mean %.3g, rmse %.3g): the prediction is far outside the "
                    "test data; check the scenario's x0_mean and x0_cov",
                    name, all.nll_mean(), all.rmse());
      *error = line;
      return false;
    }
  return true;
}

bool write_json_file(const std::string& path, const nlohmann::json& doc, std::string* error) {
  return write_output_file(path, doc.dump(1) + "\n", error);
}

bool draw_prediction_plot(const PredictionReport& report, const TrialSet& test,
                          const std::vector<Eigen::MatrixXd>& particles,
                          const std::string& png_path, const std::string& python, std::string* error) {
  if (report.runs.empty()) {
    *error = "nothing to plot";
    return false;
  }
  nlohmann::json data;
  const size_t slash = report.test_path.find_last_of('/');
  data["title"] = report.method + " - " +
                  (slash == std::string::npos ? report.test_path : report.test_path.substr(slash + 1));
  data["method"] = report.method;
  data["dt"] = report.dt;
  data["n_x"] = report.n_x;
  nlohmann::json names = nlohmann::json::array();
  for (int i = 0; i < report.n_x; ++i) names.push_back("x" + std::to_string(i));
  if (report.n_x == 2) names = {"position x0 [m]", "velocity x1 [m/s]"};
  data["state_names"] = names;
  nlohmann::json mixture = nlohmann::json::array();
  for (const GaussianMixture& m : report.runs[0].steps) mixture.push_back(mixture_json(m));
  data["mixture"] = mixture;
  nlohmann::json trials = nlohmann::json::array();
  for (const Trial& trial : test.trials)
    trials.push_back(matrix_json(trial.X.topRows(std::min<int>(trial.steps(), report.horizon + 1))));
  data["test"] = trials;
  nlohmann::json parts = nlohmann::json::array();
  for (const Eigen::MatrixXd& p : particles) parts.push_back(matrix_json(p));
  data["particles"] = parts;
  const PredictionScores s = report.runs[0].scores;
  char subtitle[160];
  std::snprintf(subtitle, sizeof subtitle, "NLL %.2f +- %.2f (diag %.2f), RMSE %.3f, seed %llu",
                s.nll_mean(), s.nll_std(), s.nll_diag_mean(), s.rmse(),
                static_cast<unsigned long long>(report.runs[0].seed));
  data["subtitle"] = subtitle;
  const std::string data_path = png_path + ".json";
  if (!write_json_file(data_path, data, error)) return false;

  return run_plot_script(python, "plot_rollout.py", data_path, png_path, error);
}

bool draw_calibration_plot(const PredictionReport& report, const std::string& png_path,
                           const std::string& python, std::string* error) {
  if (report.runs.empty()) {
    *error = "nothing to plot";
    return false;
  }
  const size_t slash = report.test_path.find_last_of('/');
  nlohmann::json data = {
      {"method", report.method},
      {"test", {{"path", slash == std::string::npos ? report.test_path : report.test_path.substr(slash + 1)},
                {"n_trials", report.n_trials}}},
      {"seeds", report.runs.size()},
      {"calibration", calibration_json(report.pooled_calibration())}};
  const std::string data_path = png_path + ".json";
  if (!write_json_file(data_path, data, error)) return false;
  return run_plot_script(python, "plot_calibration.py", data_path, png_path, error);
}

std::vector<GaussianMixture> mixtures_from_rollout(const hgp_rollout_result& result) {
  const int n = result.n_x;
  std::vector<GaussianMixture> steps(result.steps_written);
  for (int t = 0; t < result.steps_written; ++t) {
    GaussianMixture& mix = steps[t];
    mix.dim = n;
    for (int c = 0; c < result.n_components[t]; ++c) {
      const size_t at = size_t(t) * result.capacity_segments + c;
      const Eigen::Map<const Eigen::VectorXd> mean(result.mean + at * n, n);
      // Row-major storage of a symmetric matrix: reading it column-major transposes it, which
      // changes nothing but rounding asymmetry (symmetrised at factorisation).
      const Eigen::Map<const Eigen::MatrixXd> cov(result.cov + at * n * n, n, n);
      mix.add(result.weight[at], result.mode[at], mean, cov.transpose());
    }
  }
  return steps;
}

bool file_checksum(const std::string& path, std::string* checksum, std::string* error) {
  std::string bytes;
  if (!read_input_file(path, kMaxTrialCsvBytes, &bytes, error)) return false;
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", crc32(bytes.data(), bytes.size()));
  *checksum = text;
  return true;
}

namespace {

// run_eval after its inputs are loaded: the workspace, the rollouts and their scores.
bool predict_and_score_model(hgp_model* model, const Scenario& scenario, const TrialSet& test, const EvalOptions& options,
                       std::chrono::steady_clock::time_point start, double load_seconds, PredictionReport* report,
                       std::string* error) {
  if (options.mc_samples < 1 || options.seeds < 1 || options.max_components < 0) {
    *error = "--mc-samples and --seeds must be >= 1, --max-components >= 0";
    return false;
  }
  hgp_model_info info;
  hgp_model_get_info(model, &info);
  if (scenario.n_x != info.n_x || scenario.n_u != info.n_u || test.n_x != info.n_x) {
    *error = "dimensions differ: model n_x " + std::to_string(info.n_x) + " n_u " + std::to_string(info.n_u) +
             ", scenario n_x " + std::to_string(scenario.n_x) + " n_u " + std::to_string(scenario.n_u) +
             ", test n_x " + std::to_string(test.n_x);
    return false;
  }
  hgp_status status = HGP_OK;

  hgp_limits limits;
  limits.max_horizon = scenario.horizon;
  limits.max_segments = options.max_components > 0   ? options.max_components
                        : options.component_budget > 0 ? options.component_budget
                                                       : std::max(info.n_modes, 1);
  if (options.component_budget > limits.max_segments) {
    *error = "--components " + std::to_string(options.component_budget) + " is above --max-components " +
             std::to_string(limits.max_segments);
    return false;
  }
  limits.mc_samples = options.mc_samples;
  hgp_workspace* raw_ws = nullptr;
  status = hgp_workspace_new(model, &limits, &raw_ws);
  if (status != HGP_OK) {
    *error = std::string("workspace: ") + hgp_status_message(status);
    return false;
  }
  std::unique_ptr<hgp_workspace, WorkspaceCloser> workspace(raw_ws);
  std::vector<unsigned char> result_memory(
      hgp_result_size(info.n_x, limits.max_horizon, limits.max_segments) + 8);
  hgp_rollout_result result;
  void* aligned = result_memory.data() + (8 - reinterpret_cast<uintptr_t>(result_memory.data()) % 8) % 8;
  status = hgp_result_bind(&result, info.n_x, limits.max_horizon, limits.max_segments, aligned,
                           result_memory.size() - 8);
  if (status != HGP_OK) {
    *error = std::string("result: ") + hgp_status_message(status);
    return false;
  }

  hgp_rollout_request request;
  hgp_rollout_request_init(&request);
  request.horizon = scenario.horizon;
  request.x0_mean = scenario.x0_mean.data();
  request.x0_cov = scenario.x0_cov.data();
  request.initial_mode = -1;
  fill_hgp_policy(scenario, &request.policy);
  request.mc_samples = options.mc_samples;
  request.prune_weight = options.prune_weight;
  request.max_segments = limits.max_segments;
  request.variance_at_centre = options.linearised           ? HGP_PROPAGATE_LINEARISED
                               : options.variance_at_centre ? HGP_PROPAGATE_CENTRE_VARIANCE
                                                            : HGP_PROPAGATE_UNSCENTED;
  request.ignore_reset_maps = options.ignore_reset_maps ? 1 : 0;
  request.component_budget = options.component_budget;

  PredictionReport r;
  r.method = "hgp";
  r.model_path = options.model_path;
  char checksum[16];
  std::snprintf(checksum, sizeof checksum, "0x%08x", info.checksum);
  r.model_checksum = checksum;
  r.test_path = options.test_path;
  r.scenario_path = options.scenario_path;
  r.n_trials = static_cast<int>(test.trials.size());
  r.horizon = scenario.horizon;
  r.n_x = info.n_x;
  r.dt = scenario.dt;
  nlohmann::json rollout_stats = nlohmann::json::array();
  double predict_total = 0, score_total = 0;
  for (int i = 0; i < options.seeds; ++i) {
    PredictionRun run;
    run.seed = options.seed + static_cast<std::uint64_t>(i);
    request.seed = run.seed;
    hgp_rollout_stats stats;
    const auto t0 = std::chrono::steady_clock::now();
    if (options.deadline_ms > 0) {
      request.deadline_ns = monotonic_ns() + static_cast<int64_t>(options.deadline_ms * 1e6);
      request.pace_min_mc_samples = options.pace_min_mc_samples;
    }
    status = hgp_rollout(model, workspace.get(), &request, &result, &stats);
    run.predict_seconds = seconds_since(t0);
    predict_total += run.predict_seconds;
    if (status != HGP_OK && status != HGP_ERR_DEADLINE) {
      *error = "rollout (seed " + std::to_string(run.seed) + "): " + hgp_status_message(status);
      return false;
    }
    if (status == HGP_ERR_DEADLINE) {  // the result holds steps_completed < horizon steps
      char line[160];
      std::snprintf(line, sizeof line, "rollout (seed %llu): deadline of %g ms reached after %d of %d steps%s",
                    static_cast<unsigned long long>(run.seed), options.deadline_ms, stats.steps_completed,
                    request.horizon, options.pace_min_mc_samples > 0 ? " although paced" : "");
      *error = line;
      return false;
    }
    run.steps = mixtures_from_rollout(result);
    const auto t1 = std::chrono::steady_clock::now();
    if (!score_prediction(run.steps, test, &run.scores, error)) return false;
    if (!score_calibration(run.steps, test, &run.calibration, error)) return false;
    score_total += seconds_since(t1);
    rollout_stats.push_back({{"seed", run.seed},
                             {"segments_max", stats.segments_max},
                             {"mc_samples", stats.mc_samples},
                             {"mass_pruned", stats.mass_pruned},
                             {"mass_not_in_table", stats.mass_not_in_table},
                             {"covariance_repairs", stats.covariance_repairs},
                             {"jitter_escalations", stats.jitter_escalations},
                             {"elapsed_seconds", stats.elapsed_seconds},
                             {"paced_at_step", stats.paced_at_step},
                             {"max_segments_used", stats.max_segments_used},
                             {"variance_at_centre_used", stats.variance_at_centre_used}});
    r.runs.push_back(std::move(run));
  }
  r.details = {{"model_name", info.name},
               {"n_modes", info.n_modes},
               {"n_transitions", info.n_transitions},
               {"max_components", limits.max_segments},
               {"component_budget", options.component_budget},
               {"mc_samples", options.mc_samples},
               {"gp_variance", options.linearised || options.variance_at_centre ? "centre point" : "sigma points"},
               {"propagation", options.linearised ? "linearised" : "unscented"},
               {"initial_mode", "model prior (-1)"},
               {"deadline_ms", options.deadline_ms},
               {"pace_min_mc_samples", options.pace_min_mc_samples},
               {"prune_weight", options.prune_weight == 0 ? HGP_DEFAULT_PRUNE_WEIGHT : options.prune_weight},
               {"rollouts", rollout_stats}};
  if (options.ignore_reset_maps) r.details["reset_maps"] = "ignored: a mode change takes the destination's dynamics";
  r.timings = {{"load", load_seconds},
               {"predict", predict_total},
               {"score", score_total},
               {"total", seconds_since(start)}};
  *report = std::move(r);
  return true;
}

}  // namespace

bool run_eval(const EvalOptions& options, PredictionReport* report, TrialSet* test, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  char message[512] = {0};
  hgp_model* raw_model = nullptr;
  hgp_status status = hgp_model_load_file(options.model_path.c_str(), &raw_model, message, sizeof message);
  if (status != HGP_OK) {
    *error = message[0] ? std::string(message) : options.model_path + ": " + hgp_status_message(status);
    return false;
  }
  std::unique_ptr<hgp_model, ModelCloser> model(raw_model);
  Scenario scenario;
  if (!read_scenario(options.scenario_path, &scenario, error)) return false;
  if (!read_trial_csv(options.test_path, test, error)) return false;
  return predict_and_score_model(model.get(), scenario, *test, options, start, seconds_since(start), report, error);
}

bool run_eval_in_memory(const std::vector<uint8_t>& model_bytes, const Scenario& scenario, const TrialSet& test,
                        const EvalOptions& options, PredictionReport* report, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  char message[512] = {0};
  hgp_model* raw_model = nullptr;
  const hgp_status status =
      hgp_model_load_memory(model_bytes.data(), model_bytes.size(), &raw_model, message, sizeof message);
  if (status != HGP_OK) {
    *error = message[0] ? std::string(message) : std::string("model in memory: ") + hgp_status_message(status);
    return false;
  }
  std::unique_ptr<hgp_model, ModelCloser> model(raw_model);
  return predict_and_score_model(model.get(), scenario, test, options, start, seconds_since(start), report, error);
}

}  // namespace hgp
