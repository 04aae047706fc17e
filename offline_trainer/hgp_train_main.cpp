// hgp-train: learns hybrid GP models from trials (Algorithm 1), inspects model files,
// evaluates long-term predictions and runs the paper's baselines.
//
// Each subcommand is one entry of kCommands; its run function parses its own flags.
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "fit_pipeline.hpp"
#include "flag_parser.hpp"
#include "parallel_for.hpp"
#include "hgp/hgp.h"
#include "model_inspect.hpp"
#include "model_selection.hpp"
#include "output_file.hpp"
#include "scenario.hpp"
#include "trial_csv.hpp"

namespace hgp {
int run_eval_command(int argc, char** argv);      // train_eval_command.cpp
int run_baseline_command(int argc, char** argv);  // train_baseline_command.cpp
int run_compare_command(int argc, char** argv);   // train_compare_command.cpp
}  // namespace hgp

namespace {

constexpr const char* kUsage =
    "usage: hgp-train COMMAND [options]     (hgp-train COMMAND --help for its options)\n"
    "\n"
    "Learns and evaluates hybrid GP models of contact-rich motion (Khader et al., RA-L 2020).\n"
    "\n"
    "commands:\n"
    "  fit       --data TRAIN.csv --out MODEL     learn a model (Algorithm 1) and export it\n"
    "  inspect   MODEL                            modes, transitions, sizes, checksums\n"
    "  eval      --model MODEL --test TEST.csv --scenario S.json [--json OUT] [--plot OUT.png]\n"
    "                                             long-term prediction of every test trial: NLL, RMSE\n"
    "  baseline  gp|mgp|uann|switching-gp|no-reset ...\n"
    "                                             the paper's baselines and ablations, same files and metrics\n"
    "  compare   --test TEST.csv --json A.json --json B.json ... --plot OUT.png\n"
    "                                             every method's prediction against the test trials\n";

constexpr const char* kFitUsage =
    "usage: hgp-train fit --data TRAIN.csv --out MODEL [options]\n"
    "\n"
    "Learns a hybrid model from trials (CSV: trial,t,x*,u*[,f*]) and writes it as one model file.\n"
    "Clusters the features f (or the states x) with a Dirichlet-process GMM, trains a GP per mode\n"
    "on x_t+1 - x_t and a GP reset map per observed transition, and a libsvm guard.\n"
    "\n"
    "options:\n"
    "  --data PATH          training trials (required)\n"
    "  --out PATH           model file to write (required)\n"
    "  --name NAME          model name stored in the file (default: the output file's name)\n"
    "  --kmax K             DPGMM truncation (default 10; the paper used 10 sliding mass, 20 arm)\n"
    "  --alpha A            DPGMM concentration (default 0.1)\n"
    "  --dpgmm-inits N      DPGMM initialisations, best lower bound kept (default 3)\n"
    "  --min-cluster N      reassign clusters with fewer points (default 0 = off)\n"
    "  --smooth-glitch L    smooth label runs of at most L steps within a trial (default 0 = off)\n"
    "  --inducing M         sparse (VFE) GP with M inducing points above M points (default 64)\n"
    "  --gp-iterations N    exact GPs: LBFGS iterations per start (default 200)\n"
    "  --gp-restart-iterations N  sparse GPs: LBFGS iterations per start, hyperparameters only\n"
    "                       (default 15)\n"
    "  --gp-joint-iterations N    sparse GPs: LBFGS iterations of the best start's joint refinement\n"
    "                       with the inducing inputs (default 60)\n"
    "  --gp-random-starts N extra random hyperparameter starts (default 0)\n"
    "  --shared-kernel      one set of lengthscales (and inducing inputs) per GP, shared by its\n"
    "                       outputs, each output keeping its signal and noise variance; fitted on\n"
    "                       the summed likelihoods (default: a kernel per output)\n"
    "  --min-reset-samples N transitions with fewer samples get fixed reset hyperparameters (default 5)\n"
    "  --guard-folds K      cross-validation folds of the guard grid search (default 5)\n"
    "  --guard-search-points N  subsample for the grid search (default 1500, 0 = all)\n"
    "  --warm-start OLD     refit starting from the model OLD (e.g. the previous iteration's, on\n"
    "                       fewer trials): its guard's labels initialise the DPGMM (one run), each\n"
    "                       new GP matched to an old one by mode starts from its hyperparameters and\n"
    "                       inducing inputs, the guard's grid is the 3 x 3 around its C and gamma\n"
    "  --select             choose --kmax and --inducing from the data: every pair of K_max in\n"
    "                       {2, 4, 8} (those with >= 20 rows per component in every training fold)\n"
    "                       and inducing points in {32, 64} is fitted on all folds of whole\n"
    "                       trials but one and scored by the long-term prediction NLL of the\n"
    "                       scenario's rollout (as hgp-train eval, 2000 guard samples) on the\n"
    "                       held-out trials; the lowest mean over folds wins and the final model\n"
    "                       is fitted on all trials with it. Every candidate's score is printed\n"
    "                       and kept in the provenance (hgp-train inspect). Needs --scenario\n"
    "  --scenario PATH      with --select: the scenario JSON (p(x0), policy, horizon) the training\n"
    "                       trials were recorded under (a held-out trial scored against another\n"
    "                       controller's prediction measures the mismatch, not the model); every\n"
    "                       trial needs horizon + 1 steps\n"
    "  --select-folds K     with --select: folds of whole trials (default 3; 2 trials per fold)\n"
    "  --seed S             seed of every random choice (default 1)\n"
    "  --threads N          worker threads (default: cores)\n"
    "  --quiet              no progress lines\n";

int fail(const char* command, const std::string& message) {
  std::fprintf(stderr, "hgp-train %s: %s\n", command, message.c_str());
  return 2;
}

std::string base_name(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

int run_fit(int argc, char** argv) {
  hgp::FlagParser flags(argc, argv, {"quiet", "shared-kernel", "select"});
  if (flags.help_requested()) {
    std::fputs(kFitUsage, stdout);
    return 0;
  }
  hgp::FitOptions options;
  std::string data_path, out_path, name, warm_path;
  int32_t threads = int32_t(hgp::available_cores());
  uint64_t seed = 1;
  bool quiet = false;
  int32_t min_reset = options.transitions.min_learned_samples;
  // kmax 0 and inducing -1: not given (--select chooses them).
  int32_t kmax = 0, inducing = -1;
  bool select = false;
  std::string scenario_path;
  hgp::SelectionOptions selection;
  if (!flags.get_string("data", &data_path) || !flags.get_string("out", &out_path) || !flags.get_string("name", &name) ||
      !flags.get_int("kmax", 1, 100, &kmax) || !flags.get_double("alpha", 1e-6, 1e6, &options.dpgmm.alpha) ||
      !flags.get_int("dpgmm-inits", 1, 100, &options.dpgmm.n_init) ||
      !flags.get_int("min-cluster", 0, 1 << 30, &options.postprocess.min_cluster_size) ||
      !flags.get_int("smooth-glitch", 0, 100, &options.postprocess.max_glitch_length) ||
      !flags.get_int("inducing", 0, 4096, &inducing) ||
      !flags.get_int("gp-iterations", 1, 100000, &options.gp.max_iterations) ||
      !flags.get_int("gp-restart-iterations", 1, 100000, &options.gp.restart_iterations) ||
      !flags.get_int("gp-joint-iterations", 1, 100000, &options.gp.joint_iterations) ||
      !flags.get_int("gp-random-starts", 0, 100, &options.gp.random_starts) ||
      !flags.get_int("min-reset-samples", 1, 1 << 20, &min_reset) ||
      !flags.get_int("guard-folds", 2, 100, &options.guard.folds) ||
      !flags.get_int("guard-search-points", 0, 1 << 30, &options.guard.max_search_points) ||
      !flags.get_uint64("seed", &seed) || !flags.get_int("threads", 1, 256, &threads) ||
      !flags.get_switch("quiet", &quiet) || !flags.get_switch("shared-kernel", &options.gp.shared_kernel) ||
      !flags.get_string("warm-start", &warm_path) || !flags.get_switch("select", &select) ||
      !flags.get_string("scenario", &scenario_path) || !flags.get_int("select-folds", 2, 100, &selection.folds) ||
      !flags.finish())
    return fail("fit", flags.error());
  if (data_path.empty()) return fail("fit", "--data TRAIN.csv is required");
  if (out_path.empty()) return fail("fit", "--out MODEL is required");
  if (select && scenario_path.empty())
    return fail("fit", "--select needs --scenario S.json (the rollout that scores each candidate)");
  if (!select && !scenario_path.empty()) return fail("fit", "--scenario is used by --select only");
  if (select && (kmax > 0 || inducing >= 0)) return fail("fit", "--select chooses --kmax and --inducing: give either");
  if (select && !warm_path.empty()) return fail("fit", "--select and --warm-start cannot be combined");
  if (kmax > 0) options.dpgmm.kmax = kmax;
  if (inducing >= 0) options.gp.max_inducing = inducing;
  std::string output_error;
  if (!hgp::check_output_path(out_path, &output_error)) return fail("fit", output_error);
  options.transitions.min_learned_samples = min_reset;
  options.dpgmm.seed = seed;
  options.dpgmm.threads = threads;
  options.gp.seed = seed;
  options.gp.threads = threads;
  options.guard.seed = seed;
  options.guard.threads = threads;
  options.data_path = data_path;
  options.name = name.empty() ? base_name(out_path) : name;

  hgp::TrialSet data;
  std::string error;
  if (!hgp::read_trial_csv(data_path, &data, &error)) return fail("fit", error);
  hgp::WarmStart warm;
  if (!warm_path.empty()) {
    if (!hgp::load_warm_start(warm_path, data, &warm, &error)) return fail("fit", error);
    options.warm_start = &warm;
  }
  if (!quiet)
    std::printf("read: %zu trials, %d steps, n_x %d, n_u %d, n_f %d\n", data.trials.size(), data.total_steps(), data.n_x,
                data.n_u, data.n_f);
  hgp::ModelSpec model;
  hgp::FitReport report;
  auto progress = [&](const std::string& line) {
    if (!quiet) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
  };
  hgp::SelectionReport chosen;
  if (select) {
    hgp::Scenario scenario;
    if (!hgp::read_scenario(scenario_path, &scenario, &error)) return fail("fit", error);
    selection.seed = seed;
    if (!hgp::select_fit_settings(data, scenario, options, selection, &chosen, &error, progress))
      return fail("fit", error);
    std::fputs(hgp::format_selection_report(chosen).c_str(), stdout);
    options.dpgmm.kmax = chosen.candidates[size_t(chosen.chosen)].kmax;
    options.gp.max_inducing = chosen.candidates[size_t(chosen.chosen)].inducing;
  }
  if (!hgp::fit_hybrid_model(data, options, &model, &report, &error, progress)) return fail("fit", error);
  if (select) model.provenance += "; " + hgp::selection_provenance(chosen);
  if (!hgp::save_model(model, out_path, &error)) return fail("fit", error);
  std::fputs(hgp::format_fit_report(report).c_str(), stdout);
  if (select)
    std::printf("fit time: selection %.2f s + final fit %.2f s = %.2f s\n", chosen.seconds, report.timings.total,
                chosen.seconds + report.timings.total);
  std::printf("wrote %s\n", out_path.c_str());
  return 0;
}

int run_inspect(int argc, char** argv) {
  hgp::FlagParser flags(argc, argv);
  if (flags.help_requested()) {
    std::fputs("usage: hgp-train inspect MODEL\n\nPrints a model file's modes, points per mode, transitions with "
               "counts,\nGP sizes, the guard's size, provenance and checksums.\n",
               stdout);
    return 0;
  }
  const std::vector<std::string> words = flags.take_positional();
  if (!flags.finish()) return fail("inspect", flags.error());
  if (words.size() != 1) return fail("inspect", "expected exactly one MODEL path");
  std::string text, error;
  if (!hgp::inspect_model_file(words[0], &text, &error)) return fail("inspect", error);
  std::fputs(text.c_str(), stdout);
  return 0;
}

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
};
const Command kCommands[] = {
    {"fit", run_fit},
    {"inspect", run_inspect},
    {"eval", hgp::run_eval_command},
    {"baseline", hgp::run_baseline_command},
    {"compare", hgp::run_compare_command},
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  for (const Command& c : kCommands)
    if (!std::strcmp(argv[1], c.name)) return c.run(argc - 1, argv + 1);
  std::fprintf(stderr, "hgp-train: unknown command '%s' (see hgp-train --help)\n", argv[1]);
  return 2;
}
