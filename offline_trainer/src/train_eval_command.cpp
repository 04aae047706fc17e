// train_eval_command.cpp - hgp-train eval: long-term prediction of test trials (Algorithm 2)
// scored with the paper's metrics; the work is in eval_runner.hpp.
#include <cstdio>
#include <string>

#include "eval_runner.hpp"
#include "flag_parser.hpp"
#include "output_file.hpp"

// HGP_PYTHON3 (Debian's interpreter, with matplotlib) comes from CMake.

namespace hgp {
namespace {

constexpr const char* kEvalUsage =
    "usage: hgp-train eval --model MODEL --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "Predicts the scenario's rollout (p(x0), policy, horizon; the same prediction for every test\n"
    "trial, as in the paper) with the model and scores every test state x_t, t = 1..horizon:\n"
    "  NLL   -log p_t(x_t) under the predicted Gaussian mixture, full covariances (the headline);\n"
    "        also with diagonal covariances (the authors' code); mean, std and median over trials\n"
    "        and steps\n"
    "  RMSE  sqrt(mean over trials, steps and state dims of the squared error of the mean of the\n"
    "        highest-weight component)\n"
    "  calibration, per state dim on the mixture's marginal: coverage of its 1-, 2- and 3-sigma\n"
    "        central intervals (by the mixture CDF), the PIT histogram, the CRPS\n"
    "No density is floored; covariance repairs are counted and reported.\n"
    "\n"
    "options:\n"
    "  --model PATH          model file from hgp-train fit (required)\n"
    "  --test PATH           test trials CSV (required)\n"
    "  --scenario PATH       scenario JSON (required)\n"
    "  --json PATH           write the metrics, per-step arrays and the mixture as JSON\n"
    "  --plot PATH.png       draw Fig. 4a (components' means and 2-sigma bands, test trials,\n"
    "                        mode weights); the plot data go to PATH.png.json\n"
    "  --plot-calibration PATH.png  observed against nominal coverage of the central intervals\n"
    "                        (this method; the data go to PATH.png.json). For several methods:\n"
    "                        scripts/plot_calibration.py A.json B.json ... OUT.png on --json files\n"
    "  --mc-samples N        guard Monte Carlo samples per segment and step (default 2000)\n"
    "  --max-components K    mixture components kept per step (default: one per mode)\n"
    "  --components B        component budget: splits reaching the same mode stay separate\n"
    "                        components, reduced to B in total by merging the pair within a\n"
    "                        mode of least Runnalls KL bound (default 0: one Gaussian per mode,\n"
    "                        the paper's setting); at most --max-components, which defaults to B\n"
    "  --prune-weight W      drop components lighter than W of their step's mass (0 < W < 1;\n"
    "                        default 1e-6, the runtime's); the mass dropped is in the JSON\n"
    "  --no-pruning          keep every component (the paper's setting)\n"
    "  --centre-variance     GP variance at the UT's centre point only (the authors' choice and\n"
    "                        hgpd's cheapest degradation) instead of over the sigma points\n"
    "  --linearised          propagate each component to first order at its mean (the GP's mean\n"
    "                        and variance there, the covariance through the mean's Jacobian)\n"
    "                        instead of by the UT's sigma points: the cheapest propagation\n"
    "  --deadline-ms MS      give each rollout MS milliseconds from its start (default: none);\n"
    "                        a rollout that does not finish the horizon by then is an error\n"
    "  --pace-min-mc-samples N  with --deadline-ms: pace as hgpd does (the remaining steps\n"
    "                        cheaper, down to N samples, then centre variance, then one\n"
    "                        Gaussian per mode, then fewer components) instead of stopping;\n"
    "                        the JSON says from which step\n"
    "  --seed S              rollout seed (default 1)\n"
    "  --seeds R             R rollouts with seeds S..S+R-1, scores pooled (default 1)\n";

int fail_eval(const std::string& message) {
  std::fprintf(stderr, "hgp-train eval: %s\n", message.c_str());
  return 2;
}

}  // namespace

int run_eval_command(int argc, char** argv) {
  FlagParser flags(argc, argv, {"centre-variance", "linearised", "no-pruning"});
  if (flags.help_requested()) {
    std::fputs(kEvalUsage, stdout);
    return 0;
  }
  EvalOptions options;
  std::string json_path, plot_path, calibration_path;
  int32_t mc_samples = options.mc_samples, max_components = 0, seeds = 1;
  bool no_pruning = false;
  if (!flags.get_string("model", &options.model_path) || !flags.get_string("test", &options.test_path) ||
      !flags.get_string("scenario", &options.scenario_path) || !flags.get_string("json", &json_path) ||
      !flags.get_string("plot", &plot_path) || !flags.get_string("plot-calibration", &calibration_path) ||
      !flags.get_int("mc-samples", 2, 1 << 20, &mc_samples) ||
      !flags.get_int("max-components", 1, 1024, &max_components) ||
      !flags.get_int("components", 1, 1024, &options.component_budget) ||
      !flags.get_switch("centre-variance", &options.variance_at_centre) ||
      !flags.get_switch("linearised", &options.linearised) ||
      !flags.get_double("prune-weight", 1e-12, 0.999, &options.prune_weight) ||
      !flags.get_switch("no-pruning", &no_pruning) ||
      !flags.get_double("deadline-ms", 0.001, 3.6e6, &options.deadline_ms) ||
      !flags.get_int("pace-min-mc-samples", 1, 1 << 20, &options.pace_min_mc_samples) ||
      !flags.get_uint64("seed", &options.seed) || !flags.get_int("seeds", 1, 1000, &seeds) ||
      !flags.finish())
    return fail_eval(flags.error());
  if (options.model_path.empty()) return fail_eval("--model MODEL is required");
  if (options.test_path.empty()) return fail_eval("--test TEST.csv is required");
  if (options.scenario_path.empty()) return fail_eval("--scenario S.json is required");
  if (options.pace_min_mc_samples > 0 && options.deadline_ms <= 0)
    return fail_eval("--pace-min-mc-samples needs --deadline-ms");
  if (no_pruning && options.prune_weight > 0) return fail_eval("--prune-weight and --no-pruning contradict each other");
  if (no_pruning) options.prune_weight = -1;
  if (options.linearised && options.variance_at_centre)
    return fail_eval("--linearised and --centre-variance are two propagations: give one");
  options.mc_samples = mc_samples;
  options.max_components = max_components;
  options.seeds = seeds;

  PredictionReport report;
  TrialSet test;
  std::string error;
  for (const std::string* path : {&json_path, &plot_path, &calibration_path})
    if (!path->empty() && !check_output_path(*path, &error)) return fail_eval(error);
  if (!run_eval(options, &report, &test, &error)) return fail_eval(error);
  if (!check_report_finite(report, &error)) return fail_eval(error);
  std::fputs(format_prediction_table(report).c_str(), stdout);
  if (!json_path.empty()) {
    if (!write_json_file(json_path, prediction_report_json(report), &error)) return fail_eval(error);
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!plot_path.empty()) {
    if (!draw_prediction_plot(report, test, {}, plot_path, HGP_PYTHON3, &error))
      return fail_eval(error);
    std::printf("wrote %s\n", plot_path.c_str());
  }
  if (!calibration_path.empty()) {
    if (!draw_calibration_plot(report, calibration_path, HGP_PYTHON3, &error)) return fail_eval(error);
    std::printf("wrote %s\n", calibration_path.c_str());
  }
  return 0;
}

}  // namespace hgp
