// train_baseline_command.cpp - hgp-train baseline gp|mgp|uann|switching-gp|no-reset: the
// paper's baselines and ablations on the same files and metrics as hgp-train eval (the work is
// in baseline_gp.hpp, baseline_mgp.hpp, baseline_uann.hpp, baseline_switching_gp.hpp; their
// shared particle loop and report in baseline_particles.hpp; no-reset is eval_runner.hpp's
// rollout with the reset maps switched off).
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "baseline_gp.hpp"
#include "baseline_mgp.hpp"
#include "baseline_switching_gp.hpp"
#include "baseline_uann.hpp"
#include "flag_parser.hpp"
#include "parallel_for.hpp"
#include "output_file.hpp"

// HGP_PYTHON3 (Debian's interpreter, with matplotlib) comes from CMake.

namespace hgp {
namespace {

constexpr const char* kBaselineUsage =
    "usage: hgp-train baseline gp|mgp|uann|switching-gp|no-reset [options]\n"
    "       (hgp-train baseline gp --help)\n"
    "\n"
    "The paper's baselines and ablations, scored exactly like hgp-train eval (same JSON shape):\n"
    "  gp            one SE-ARD GP on all training pairs, particles, a DPGMM per step\n"
    "  mgp           manifold GP: MLP features under an SE-ARD GP, trained jointly\n"
    "  uann          PETS: bootstrap ensemble of 5 probabilistic MLPs, TS-infinity or averaged particles\n"
    "  switching-gp  per-mode GPs switched by the guard, no reset maps (Calandra et al. 2015), particles\n"
    "  no-reset      an hgp model's Algorithm 2 with each mode change taking the destination's\n"
    "                dynamics instead of the reset map (\"our method minus reset map\")\n";

constexpr const char* kGpUsage =
    "usage: hgp-train baseline gp --data TRAIN.csv --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "One multi-output GP (SE-ARD, independent outputs, Gaussian noise; maximum marginal likelihood)\n"
    "on every training pair (x_t, u_t) -> x_t+1 - x_t: Titsias' sparse VFE GP with --inducing M\n"
    "inducing points when there are more than M pairs, the exact GP with --inducing 0. P particles\n"
    "from the scenario's p(x0), each propagated with the policy (sampled noise) and a sampled GP\n"
    "prediction (mean + sqrt(variance incl. noise) * N(0,1)); per step a DPGMM (kmax 5) fitted to\n"
    "the particles is the density (each component's covariance floored, below). NLL (full\n"
    "covariances, the headline; also diagonal; mean and median), the RMSE of the highest-weight\n"
    "component's mean and the calibration (coverage, PIT, CRPS), as in hgp-train eval.\n"
    "\n"
    "options:\n"
    "  --data PATH        training trials CSV (required)\n"
    "  --test PATH        test trials CSV (required)\n"
    "  --scenario PATH    scenario JSON (required)\n"
    "  --json PATH        write the metrics, per-step arrays and mixtures as JSON\n"
    "  --plot PATH.png    draw the prediction (particles, DPGMM components, test trials)\n"
    "  --plot-calibration PATH.png  observed against nominal coverage of the central intervals\n"
    "                     (as hgp-train eval --plot-calibration)\n"
    "  --particles P      particles (default 50, the paper's)\n"
    "  --inducing M       sparse VFE above M training pairs; 0 = exact GP (default 256)\n"
    "  --gp-iterations N  LBFGS iterations per start (default 100)\n"
    "  --kmax K           DPGMM truncation per step (default 5)\n"
    "  --no-covariance-floor  score the DPGMM components as fitted; by default each is raised to\n"
    "                     at least the median one-step predictive variance of its step (a cluster\n"
    "                     of a few particles cannot collapse; the unfloored NLL is in the JSON)\n"
    "  --seed S           prediction seed; also the GP training seed (default 1)\n"
    "  --seeds R          R predictions with seeds S..S+R-1 from one trained GP (default 1)\n"
    "  --threads N        GP training threads (default: cores)\n";

int fail_baseline(const char* what, const std::string& message) {
  std::fprintf(stderr, "hgp-train baseline %s: %s\n", what, message.c_str());
  return 2;
}

constexpr const char* kMgpUsage =
    "usage: hgp-train baseline mgp --data TRAIN.csv --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "Manifold GP (Calandra et al. 2016): per output dimension of dx, an MLP feature map\n"
    "[n_in -> 32 -> 32 -> q] (q = 2 for n_x <= 2, the sliding mass; 3 otherwise, the arm; tanh hidden\n"
    "layers, linear output) under an SE-ARD GP, weights and kernel hyperparameters trained jointly on\n"
    "the exact log marginal likelihood (analytic gradients, Ceres LBFGS). More than --max-points\n"
    "training pairs are subsampled (seeded, uniform without replacement). Particles, per-step DPGMM\n"
    "and metrics as hgp-train baseline gp.\n"
    "\n"
    "options:\n"
    "  --data, --test, --scenario, --json, --plot, --plot-calibration, --particles, --kmax,\n"
    "  --no-covariance-floor, --seed, --seeds\n"
    "                     as hgp-train baseline gp (--seed also seeds the training)\n"
    "  --arch W1,...,q    hidden widths and feature count (default 32,32,2 or 32,32,3)\n"
    "  --activation A     tanh (default) or sigmoid hidden units (Calandra et al.'s choice)\n"
    "  --max-points N     subsample cap, 0 = every pair (default 500)\n"
    "  --iterations N     LBFGS iterations per restart (default 150)\n"
    "  --restarts R       MLP initialisations per output, best NLML kept (default 1)\n"
    "  --threads N        outputs trained in parallel (default: cores)\n";

constexpr const char* kUannUsage =
    "usage: hgp-train baseline uann --data TRAIN.csv --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "PETS (Chua et al. 2018): 5 probabilistic MLPs (swish; [16,16,16] for n_x <= 2, else [64,64,64])\n"
    "outputting mean and bounded log-variance of the standardised dx, each trained with Adam on its\n"
    "own bootstrap resample. Propagation of the particles:\n"
    "  ts-inf   TS-infinity: particle p follows member p mod 5 for the whole horizon (default)\n"
    "  average  the moment-matched ensemble Gaussian, sampled per particle and step (the paper's\n"
    "           fallback where TS-infinity diverged)\n"
    "Per-step DPGMM and metrics as hgp-train baseline gp; the JSON states the propagation.\n"
    "\n"
    "options:\n"
    "  --data, --test, --scenario, --json, --plot, --plot-calibration, --particles, --kmax,\n"
    "  --no-covariance-floor, --seed, --seeds\n"
    "                     as hgp-train baseline gp (--seed also seeds the training)\n"
    "  --propagation P    ts-inf (default) or average\n"
    "  --arch W1,W2,...   hidden widths (default 16,16,16 or 64,64,64)\n"
    "  --members B        ensemble size (default 5)\n"
    "  --steps N          Adam steps per member (default 5000)\n"
    "  --batch N          minibatch size (default 32)\n"
    "  --learning-rate R  Adam step size (default 1e-3)\n"
    "  --threads N        members trained in parallel (default: cores)\n";

constexpr const char* kSwitchingGpUsage =
    "usage: hgp-train baseline switching-gp --data TRAIN.csv --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "The switching GP of the paper's Fig. 6d (Calandra et al. 2015): per-mode GPs and a guard, a mode\n"
    "change just switches the dynamics. Modes from hgp-train fit's DPGMM; each training pair\n"
    "(x_t, u_t) -> x_t+1 belongs to the mode of x_t+1 (a mode with fewer than --min-mode-pairs pairs\n"
    "is folded into the mode of x_t); one GP per mode on all of its pairs, the jumps at mode changes\n"
    "included (there are no reset maps); the guard is hgp-train fit's SVM on (x_t, u_t) -> mode.\n"
    "Particles: at every step the guard picks each particle's GP, any mode allowed. Per-step DPGMM and\n"
    "metrics as hgp-train baseline gp.\n"
    "\n"
    "options:\n"
    "  --data, --test, --scenario, --json, --plot, --plot-calibration, --particles, --kmax,\n"
    "  --no-covariance-floor, --seed, --seeds\n"
    "                     as hgp-train baseline gp (--seed also seeds the training)\n"
    "  --mode-kmax K      DPGMM truncation of the modes (default 10, hgp-train fit's --kmax)\n"
    "  --mode-alpha A     DPGMM concentration (default 0.1, hgp-train fit's --alpha)\n"
    "  --inducing M       sparse VFE GPs above M pairs (default 64, hgp-train fit's)\n"
    "  --min-mode-pairs N modes with fewer pairs have no GP of their own (default 5)\n"
    "  --threads N        training threads (default: cores)\n";

constexpr const char* kNoResetUsage =
    "usage: hgp-train baseline no-reset --model MODEL --test TEST.csv --scenario S.json [options]\n"
    "\n"
    "\"Our method minus reset map\" (the paper's Fig. 6d): hgp-train eval's prediction with an\n"
    "hgp-train fit model, Algorithm 2 unchanged (guard split, transition table, moment matching)\n"
    "except that a mode change i -> j propagates with mode j's dynamics, x' = x + f_j(x, u), instead\n"
    "of the reset map r_ij (hgp_rollout_request.ignore_reset_maps). Metrics and JSON as eval.\n"
    "\n"
    "options:\n"
    "  --model PATH       model file from hgp-train fit (required)\n"
    "  --test PATH        test trials CSV (required)\n"
    "  --scenario PATH    scenario JSON (required)\n"
    "  --json, --plot, --plot-calibration   as hgp-train eval\n"
    "  --mc-samples N     guard samples per segment and step (default 2000)\n"
    "  --max-components K mixture components kept per step (default: one per mode)\n"
    "  --seed S           rollout seed (default 1)\n"
    "  --seeds R          R rollouts with seeds S..S+R-1, scores pooled (default 1)\n";

// Flags every baseline shares; false with flags.error() set.
struct CommonBaselineFlags {
  std::string train_path, test_path, scenario_path, json_path, plot_path, calibration_path;
  BaselinePredictionOptions prediction;
  int32_t threads = int32_t(available_cores());
};

bool parse_common_flags(FlagParser* flags, CommonBaselineFlags* common, std::string* error) {
  int32_t particles = common->prediction.particles, kmax = common->prediction.mixture.kmax, seeds = 1;
  bool no_floor = false;
  if (!flags->get_string("data", &common->train_path) ||
      !flags->get_string("plot-calibration", &common->calibration_path) ||
      !flags->get_switch("no-covariance-floor", &no_floor) || !flags->get_string("test", &common->test_path) ||
      !flags->get_string("scenario", &common->scenario_path) || !flags->get_string("json", &common->json_path) ||
      !flags->get_string("plot", &common->plot_path) || !flags->get_int("particles", 2, 1 << 20, &particles) ||
      !flags->get_int("kmax", 1, 100, &kmax) || !flags->get_uint64("seed", &common->prediction.seed) ||
      !flags->get_int("seeds", 1, 1000, &seeds) || !flags->get_int("threads", 1, 256, &common->threads)) {
    *error = flags->error();
    return false;
  }
  common->prediction.particles = particles;
  common->prediction.mixture.kmax = kmax;
  common->prediction.seeds = seeds;
  common->prediction.covariance_floor = !no_floor;
  return true;
}

// A bad --json, --plot or --plot-calibration is refused before any training.
bool check_outputs(const std::string& json_path, const std::string& plot_path,
                   const std::string& calibration_path, std::string* error) {
  for (const std::string* path : {&json_path, &plot_path, &calibration_path})
    if (!path->empty() && !check_output_path(*path, error)) return false;
  return true;
}

bool check_required(const CommonBaselineFlags& common, std::string* error) {
  if (common.train_path.empty()) *error = "--data TRAIN.csv is required";
  else if (common.test_path.empty()) *error = "--test TEST.csv is required";
  else if (common.scenario_path.empty()) *error = "--scenario S.json is required";
  else return check_outputs(common.json_path, common.plot_path, common.calibration_path, error);
  return false;
}

// Prints the table, writes the JSON and the plot a baseline was asked for.
int write_outputs(const char* what, const BaselineResult& result, const TrialSet& test,
                  const std::string& json_path, const std::string& plot_path,
                  const std::string& calibration_path) {
  std::string error;
  if (!check_report_finite(result.report, &error)) return fail_baseline(what, error);
  std::fputs(format_prediction_table(result.report).c_str(), stdout);
  if (!json_path.empty()) {
    if (!write_json_file(json_path, prediction_report_json(result.report), &error)) return fail_baseline(what, error);
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!plot_path.empty()) {
    if (!draw_prediction_plot(result.report, test, result.particles, plot_path, HGP_PYTHON3, &error))
      return fail_baseline(what, error);
    std::printf("wrote %s\n", plot_path.c_str());
  }
  if (!calibration_path.empty()) {
    if (!draw_calibration_plot(result.report, calibration_path, HGP_PYTHON3, &error)) return fail_baseline(what, error);
    std::printf("wrote %s\n", calibration_path.c_str());
  }
  return 0;
}

int run_mgp(int argc, char** argv) {
  FlagParser flags(argc, argv, {"no-covariance-floor"});
  if (flags.help_requested()) {
    std::fputs(kMgpUsage, stdout);
    return 0;
  }
  CommonBaselineFlags common;
  MgpBaselineOptions options;
  std::string error, arch, activation;
  int32_t max_points = options.mgp.max_points, iterations = options.mgp.iterations,
          restarts = options.mgp.restarts;
  if (!parse_common_flags(&flags, &common, &error)) return fail_baseline("mgp", error);
  if (!flags.get_string("arch", &arch) || !flags.get_string("activation", &activation) ||
      !flags.get_int("max-points", 0, 1 << 20, &max_points) ||
      !flags.get_int("iterations", 1, 100000, &iterations) || !flags.get_int("restarts", 1, 100, &restarts) ||
      !flags.finish())
    return fail_baseline("mgp", flags.error());
  if (!check_required(common, &error)) return fail_baseline("mgp", error);
  if (!arch.empty()) {
    std::vector<int> widths;
    if (!parse_layer_widths(arch, &widths) || widths.size() < 2)
      return fail_baseline("mgp", "--arch wants hidden widths and the feature count, e.g. 32,32,2");
    options.mgp.features = widths.back();
    widths.pop_back();
    options.mgp.hidden = widths;
  }
  if (!activation.empty() && (!parse_activation(activation, &options.mgp.activation) ||
                              (options.mgp.activation != Activation::kTanh &&
                               options.mgp.activation != Activation::kSigmoid)))
    return fail_baseline("mgp", "--activation must be tanh or sigmoid");
  options.train_path = common.train_path;
  options.test_path = common.test_path;
  options.scenario_path = common.scenario_path;
  options.prediction = common.prediction;
  options.mgp.max_points = max_points;
  options.mgp.iterations = iterations;
  options.mgp.restarts = restarts;
  options.mgp.seed = common.prediction.seed;
  options.mgp.threads = common.threads;
  BaselineResult result;
  TrialSet test;
  if (!run_mgp_baseline(options, &result, &test, &error)) return fail_baseline("mgp", error);
  return write_outputs("mgp", result, test, common.json_path, common.plot_path, common.calibration_path);
}

int run_uann(int argc, char** argv) {
  FlagParser flags(argc, argv, {"no-covariance-floor"});
  if (flags.help_requested()) {
    std::fputs(kUannUsage, stdout);
    return 0;
  }
  CommonBaselineFlags common;
  UannBaselineOptions options;
  std::string error, arch, propagation;
  int32_t members = options.uann.members, steps = options.uann.steps, batch = options.uann.batch;
  double learning_rate = options.uann.adam.learning_rate;
  if (!parse_common_flags(&flags, &common, &error)) return fail_baseline("uann", error);
  if (!flags.get_string("arch", &arch) || !flags.get_string("propagation", &propagation) ||
      !flags.get_int("members", 1, 100, &members) || !flags.get_int("steps", 1, 10000000, &steps) ||
      !flags.get_int("batch", 1, 1 << 20, &batch) ||
      !flags.get_double("learning-rate", 1e-8, 1.0, &learning_rate) || !flags.finish())
    return fail_baseline("uann", flags.error());
  if (!check_required(common, &error)) return fail_baseline("uann", error);
  if (!arch.empty() && !parse_layer_widths(arch, &options.uann.hidden))
    return fail_baseline("uann", "--arch wants hidden widths, e.g. 16,16,16");
  if (!propagation.empty() && !parse_propagation(propagation, &options.propagation))
    return fail_baseline("uann", "--propagation must be ts-inf or average");
  options.train_path = common.train_path;
  options.test_path = common.test_path;
  options.scenario_path = common.scenario_path;
  options.prediction = common.prediction;
  options.uann.members = members;
  options.uann.steps = steps;
  options.uann.batch = batch;
  options.uann.adam.learning_rate = learning_rate;
  options.uann.seed = common.prediction.seed;
  options.uann.threads = common.threads;
  BaselineResult result;
  TrialSet test;
  if (!run_uann_baseline(options, &result, &test, &error)) return fail_baseline("uann", error);
  return write_outputs("uann", result, test, common.json_path, common.plot_path, common.calibration_path);
}

int run_gp(int argc, char** argv) {
  FlagParser flags(argc, argv, {"no-covariance-floor"});
  if (flags.help_requested()) {
    std::fputs(kGpUsage, stdout);
    return 0;
  }
  GpBaselineOptions options;
  std::string json_path, plot_path, calibration_path;
  bool no_floor = false;
  int32_t particles = options.particles, inducing = options.inducing, iterations = options.gp_iterations,
          kmax = options.mixture.kmax, seeds = 1;
  int32_t threads = int32_t(available_cores());
  if (!flags.get_string("data", &options.train_path) || !flags.get_string("test", &options.test_path) ||
      !flags.get_string("scenario", &options.scenario_path) || !flags.get_string("json", &json_path) ||
      !flags.get_string("plot", &plot_path) || !flags.get_string("plot-calibration", &calibration_path) ||
      !flags.get_switch("no-covariance-floor", &no_floor) ||
      !flags.get_int("particles", 2, 1 << 20, &particles) || !flags.get_int("inducing", 0, 1 << 16, &inducing) ||
      !flags.get_int("gp-iterations", 1, 100000, &iterations) || !flags.get_int("kmax", 1, 100, &kmax) ||
      !flags.get_uint64("seed", &options.seed) || !flags.get_int("seeds", 1, 1000, &seeds) ||
      !flags.get_int("threads", 1, 256, &threads) || !flags.finish())
    return fail_baseline("gp", flags.error());
  if (options.train_path.empty()) return fail_baseline("gp", "--data TRAIN.csv is required");
  if (options.test_path.empty()) return fail_baseline("gp", "--test TEST.csv is required");
  if (options.scenario_path.empty()) return fail_baseline("gp", "--scenario S.json is required");
  std::string output_error;
  if (!check_outputs(json_path, plot_path, calibration_path, &output_error)) return fail_baseline("gp", output_error);
  options.covariance_floor = !no_floor;
  options.particles = particles;
  options.inducing = inducing;
  options.gp_iterations = iterations;
  options.mixture.kmax = kmax;
  options.seeds = seeds;
  options.threads = threads;

  GpBaselineResult result;
  TrialSet test;
  std::string error;
  if (!run_gp_baseline(options, &result, &test, &error)) return fail_baseline("gp", error);
  return write_outputs("gp", result, test, json_path, plot_path, calibration_path);
}

int run_switching_gp(int argc, char** argv) {
  FlagParser flags(argc, argv, {"no-covariance-floor"});
  if (flags.help_requested()) {
    std::fputs(kSwitchingGpUsage, stdout);
    return 0;
  }
  CommonBaselineFlags common;
  SwitchingGpBaselineOptions options;
  std::string error;
  if (!parse_common_flags(&flags, &common, &error)) return fail_baseline("switching-gp", error);
  if (!flags.get_int("mode-kmax", 1, 100, &options.dpgmm.kmax) ||
      !flags.get_double("mode-alpha", 1e-6, 1e6, &options.dpgmm.alpha) ||
      !flags.get_int("inducing", 0, 4096, &options.gp.max_inducing) ||
      !flags.get_int("min-mode-pairs", 2, 1 << 20, &options.min_mode_pairs) || !flags.finish())
    return fail_baseline("switching-gp", flags.error());
  if (!check_required(common, &error)) return fail_baseline("switching-gp", error);
  options.train_path = common.train_path;
  options.test_path = common.test_path;
  options.scenario_path = common.scenario_path;
  options.prediction = common.prediction;
  options.dpgmm.seed = common.prediction.seed;
  options.gp.seed = common.prediction.seed;
  options.guard.seed = common.prediction.seed;
  options.threads = common.threads;
  BaselineResult result;
  TrialSet test;
  if (!run_switching_gp_baseline(options, &result, &test, &error)) return fail_baseline("switching-gp", error);
  return write_outputs("switching-gp", result, test, common.json_path, common.plot_path, common.calibration_path);
}

int run_no_reset(int argc, char** argv) {
  FlagParser flags(argc, argv);
  if (flags.help_requested()) {
    std::fputs(kNoResetUsage, stdout);
    return 0;
  }
  EvalOptions options;
  options.ignore_reset_maps = true;
  std::string json_path, plot_path, calibration_path, error;
  int32_t mc_samples = options.mc_samples, max_components = 0, seeds = 1;
  if (!flags.get_string("model", &options.model_path) || !flags.get_string("test", &options.test_path) ||
      !flags.get_string("scenario", &options.scenario_path) || !flags.get_string("json", &json_path) ||
      !flags.get_string("plot", &plot_path) || !flags.get_string("plot-calibration", &calibration_path) ||
      !flags.get_int("mc-samples", 2, 1 << 20, &mc_samples) ||
      !flags.get_int("max-components", 1, 1024, &max_components) ||
      !flags.get_uint64("seed", &options.seed) || !flags.get_int("seeds", 1, 1000, &seeds) || !flags.finish())
    return fail_baseline("no-reset", flags.error());
  if (options.model_path.empty()) return fail_baseline("no-reset", "--model MODEL is required");
  if (options.test_path.empty()) return fail_baseline("no-reset", "--test TEST.csv is required");
  if (options.scenario_path.empty()) return fail_baseline("no-reset", "--scenario S.json is required");
  if (!check_outputs(json_path, plot_path, calibration_path, &error)) return fail_baseline("no-reset", error);
  options.mc_samples = mc_samples;
  options.max_components = max_components;
  options.seeds = seeds;
  BaselineResult result;
  TrialSet test;
  if (!run_eval(options, &result.report, &test, &error)) return fail_baseline("no-reset", error);
  result.report.method = "no-reset";
  return write_outputs("no-reset", result, test, json_path, plot_path, calibration_path);
}

}  // namespace

int run_baseline_command(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kBaselineUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string which = argv[1];
  if (which == "gp") return run_gp(argc - 1, argv + 1);
  if (which == "mgp") return run_mgp(argc - 1, argv + 1);
  if (which == "uann") return run_uann(argc - 1, argv + 1);
  if (which == "switching-gp") return run_switching_gp(argc - 1, argv + 1);
  if (which == "no-reset") return run_no_reset(argc - 1, argv + 1);
  std::fprintf(stderr, "hgp-train baseline: unknown baseline '%s' (gp, mgp, uann, switching-gp or no-reset)\n",
               which.c_str());
  return 2;
}

}  // namespace hgp
