// hgp-sim: simulators that write the experiments' datasets (docs/DESIGN.md section 2).
//
//   hgp-sim sliding-mass --out DIR [--seed S]
//   hgp-sim arm --out DIR [--seed S] [--model PATH]
//   hgp-sim sliding-mass|arm --policy FILE --trials N --out DIR        (linear_policy.hpp)
//   hgp-sim arm --play [--lcm-url URL] [--request-at 0,20,40] ...   (arm_play.hpp)
//   hgp-sim arm-plot --rollout EVAL.json --test TEST.csv --out PNG  (arm_fk_plot.hpp)
//
// Each subcommand is one entry of kCommands with its own run function; a new simulator (the
// MuJoCo arm, with its --play) adds an entry and a run function, and reuses parse_flags.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fstream>
#include <sstream>

#include "arm_fk_plot.hpp"
#include "arm_play.hpp"
#include "arm_sim.hpp"
#include "arm_tip_cost.hpp"
#include "data_files.hpp"
#include "input_file.hpp"
#include "linear_policy.hpp"
#include "output_file.hpp"
#include "sliding_mass.hpp"
#include "trial_csv.hpp"

namespace {

// An `hgp-train eval --json` report: its per-step mixture for the whole horizon.
constexpr uint64_t kMaxRolloutJsonBytes = uint64_t(256) << 20;

constexpr const char* kUsage =
    "usage: hgp-sim COMMAND --out DIR [--seed S] [--model PATH]\n"
    "\n"
    "Simulates an experiment of Khader et al. (RA-L 2020) and writes D15_train.csv,\n"
    "D15_test.csv, D40_train.csv, D40_test.csv and scenario.json into DIR.\n"
    "\n"
    "commands:\n"
    "  sliding-mass   1-D block pulled across a sticky point: free motion, halt, then stick\n"
    "                 or slip (jump to 5 m/s) under kinetic friction; T = 75, dt = 0.05 s\n"
    "  arm            MuJoCo 7-DOF arm with a peg: down onto a wooden platform, along Y to\n"
    "                 a steel plate's edge, along X along it; T = 100, dt = 0.05 s\n"
    "  arm --play     plays the arm's test controller over LCM against hgpd (below)\n"
    "  COMMAND --policy FILE   runs a given policy instead of the datasets' controller (below)\n"
    "  arm-plot       Fig. 6a/6c plots of an arm rollout (below)\n"
    "\n"
    "options:\n"
    "  --out DIR      output directory (created if missing); required\n"
    "  --seed S       random seed, an unsigned 64-bit integer (default 1); the same seed\n"
    "                 writes identical files\n"
    "  --model PATH   arm only: the MJCF to simulate (default: arm_peg.xml from\n"
    "                 PREFIX/share/hgp/models where installed, else sim/models)\n"
    "  --help         this text\n"
    "  arm also writes train_scenario.json (scenario.json for D15_train's controller, P gains\n"
    "  x1 instead of the test's x0.9: hgp-train fit --select scores held-out training trials\n"
    "  by it), tip_cost.json (the peg tip's error along the reference as a quadratic\n"
    "  cost over the state, for hgp-plan --cost) and reference.csv (the tip path and its IK).\n"
    "\n"
    "usage: hgp-sim sliding-mass|arm --policy FILE --trials N --out DIR [--seed S] [--model PATH (arm)]\n"
    "\n"
    "Runs N trials of the policy in FILE in the true simulator and writes DIR/policy_trials.csv\n"
    "(the datasets' columns). FILE is a scenario file (the schema of scenario.json; hgp-plan\n"
    "--policy-out writes one): u_t = clip(K_t x_t + k_t + e_t, u_min, u_max), e_t ~ N(0, S_t),\n"
    "acting on the recorded state (the sliding mass's measured one); its p(x_0) is not used, each\n"
    "trial draws the simulator's own initial state. Its state and action sizes, horizon and dt\n"
    "must be the experiment's. Trial i draws from its own stream of (S, i): two policies run\n"
    "with one seed see the same initial states.\n"
    "  --trials N     1..100000\n"
    "\n"
    "usage: hgp-sim arm --play [--lcm-url URL] [options]\n"
    "\n"
    "Plays one trial of the arm's test controller in real time: publishes hgp.robot_state_t on\n"
    "HGP_ROBOT_STATE every step (dt = 0.05 s) and asks hgpd for a rollout from the current state\n"
    "at the chosen steps; prints NLL and RMSE of each prediction against the rest of the trial.\n"
    "  --lcm-url URL      default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n"
    "  --request-at LIST  steps at which to request a rollout, e.g. 0,20,40 (default 0)\n"
    "  --horizon N        steps per request (default: to the end of the trial)\n"
    "  --hgp-model PATH   the model hgpd serves: its guard names the mode each request\n"
    "                     starts in (default: -1, the model's prior)\n"
    "  --gain-scale G     P-gain scale of the played trial (default 0.9, the test set's)\n"
    "  --speed X          X times real time (default 1; tests use more)\n"
    "  --log PATH.csv     per request and step: the most likely component's mode, weight,\n"
    "                     mean and std per state dim, the actual state, and the step's NLL\n"
    "  --mc-samples N, --max-components N, --deadline-ms MS   per request (default: hgpd's)\n"
    "  --timeout-ms MS    wait this long for the last replies (default 10000)\n"
    "  --seed S           the trial's initial state and reference noise (default 1)\n"
    "  --model PATH       the MJCF, as above\n"
    "  Exit: 0 every request answered, 1 an error, 2 bad flags, 3 a request got no reply.\n"
    "\n"
    "usage: hgp-sim arm-plot --rollout EVAL.json --test TEST.csv --out PNG [--joint J]\n"
    "\n"
    "Fig. 6a and 6c of the paper from `hgp-train eval --json`: each component's tip position\n"
    "(unscented transform through the forward kinematics), mean and 2-sigma per X/Y/Z, with the\n"
    "test trials; and joint J's velocity (default: the one that jumps most at the contacts).\n"
    "Writes the plot data to PNG.json and draws it with scripts/plot_arm.py.\n";

// A one-line error and the exit code for bad usage.
int usage_error(const std::string& message) {
  std::fprintf(stderr, "hgp-sim: %s (see hgp-sim --help)\n", message.c_str());
  return 2;
}

bool parse_seed(const std::string& text, std::uint64_t* seed) {
  if (text.empty() || text[0] < '0' || text[0] > '9') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *seed = value;
  return true;
}

// --name VALUE flags; `allowed` lists the names a command accepts. Repeats are an error.
bool parse_flags(const std::vector<std::string>& args, const std::vector<std::string>& allowed,
                 std::map<std::string, std::string>* flags, std::string* error) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& name = args[i];
    bool known = false;
    for (const auto& a : allowed) known = known || a == name;
    if (!known) {
      *error = (name.rfind("--", 0) == 0 ? "unknown flag '" : "unexpected argument '") + name + "'";
      return false;
    }
    if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0) {
      *error = "flag " + name + " needs a value";
      return false;
    }
    if (flags->count(name)) {
      *error = "flag " + name + " given twice";
      return false;
    }
    (*flags)[name] = args[++i];
  }
  return true;
}

bool parse_int(const std::string& text, long min, long max, int* value) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || errno != 0 || *end != '\0' || v < min || v > max) return false;
  *value = int(v);
  return true;
}

// --policy FILE --trials N --out DIR: the policy, the count and the CSV path; 0, or the exit code.
struct PolicyRun {
  hgp::LinearPolicy policy;
  int trials = 0;
  std::string csv_path;
};
int parse_policy_run(std::map<std::string, std::string>& flags, const hgp::PolicyShape& shape, PolicyRun* run) {
  if (!flags.count("--trials") || !parse_int(flags["--trials"], 1, 100000, &run->trials))
    return usage_error("--policy needs --trials N, 1..100000");
  std::string error;
  if (!run->policy.load(flags["--policy"], shape, &error)) {
    std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(flags["--out"], ec);
  if (ec) {
    std::fprintf(stderr, "hgp-sim: %s: cannot create directory: %s\n", flags["--out"].c_str(), ec.message().c_str());
    return 1;
  }
  run->csv_path = (std::filesystem::path(flags["--out"]) / "policy_trials.csv").string();
  return 0;
}

int run_sliding_mass(const std::vector<std::string>& args) {
  std::map<std::string, std::string> flags;
  std::string error;
  if (!parse_flags(args, {"--out", "--seed", "--policy", "--trials"}, &flags, &error)) return usage_error(error);
  if (!flags.count("--out") || flags["--out"].empty()) return usage_error("--out DIR is required");
  std::uint64_t seed = 1;
  if (flags.count("--seed") && !parse_seed(flags["--seed"], &seed))
    return usage_error("--seed must be an unsigned 64-bit integer, got '" + flags["--seed"] + "'");
  const std::string& out = flags["--out"];
  const hgp::SlidingMassParams params;

  if (flags.count("--policy")) {
    PolicyRun run;
    if (const int code = parse_policy_run(flags, {"sliding mass", 2, 1, params.horizon, params.dt}, &run)) return code;
    int clipped = 0;
    const hgp::SlidingMassSet set = hgp::simulate_sliding_mass_policy(params, run.policy, run.trials, seed, &clipped);
    if (!hgp::write_trial_csv(run.csv_path, hgp::to_trial_set(set), &error)) {
      std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
      return 1;
    }
    double final_position = 0;
    for (const auto& trial : set.trials) final_position += trial.X_true(params.horizon, 0) / set.size();
    std::printf("hgp-sim sliding-mass --policy %s: %d trials (seed %llu), %d slip, mean final position %.4f m, "
                "%d actions clipped; wrote %s\n",
                flags["--policy"].c_str(), set.size(), static_cast<unsigned long long>(seed), set.slips(),
                final_position, clipped, run.csv_path.c_str());
    return 0;
  }
  if (flags.count("--trials")) return usage_error("--trials needs --policy FILE");

  const hgp::SlidingMassData data = hgp::generate_sliding_mass_data(params, seed);
  if (!hgp::write_sliding_mass_data(data, out, &error)) {
    std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
    return 1;
  }

  std::printf("hgp-sim sliding-mass: seed %llu, %d rows per trial, wrote %s\n",
              static_cast<unsigned long long>(seed), params.horizon + 1, out.c_str());
  const std::pair<const char*, const hgp::SlidingMassSet*> files[] = {
      {"D15_train.csv", &data.d15_train},
      {"D15_test.csv", &data.test},
      {"D40_train.csv", &data.d40_train},
      {"D40_test.csv", &data.test}};
  for (const auto& [name, set] : files) {
    std::printf("  %-14s %3d trials  %3d slip  %3d stick", name, set->size(), set->slips(),
                set->size() - set->slips());
    if (set->redraws > 0) std::printf("  (redrawn %d time%s to show both outcomes)", set->redraws,
                                         set->redraws == 1 ? "" : "s");
    std::printf("\n");
  }
  std::printf("  %-14s horizon %d, dt %g s, policy u = K x + k + e (time-invariant)\n",
              "scenario.json", params.horizon, params.dt);
  std::printf("  D40_train.csv starts with the D15_train.csv trials; the test files are identical\n");
  return 0;
}

bool parse_positive(const std::string& text, double* value) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0.0) || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

// "0,20,40" -> {0, 20, 40}.
bool parse_step_list(const std::string& text, std::vector<int>* steps) {
  std::stringstream in(text);
  std::string item;
  steps->clear();
  while (std::getline(in, item, ',')) {
    int v = 0;
    if (!parse_int(item, 0, 1 << 20, &v)) return false;
    steps->push_back(v);
  }
  return !steps->empty();
}

int run_arm_play(const std::vector<std::string>& args) {
  std::map<std::string, std::string> flags;
  std::string error;
  if (!parse_flags(args, {"--lcm-url", "--request-at", "--horizon", "--hgp-model", "--gain-scale",
                          "--speed", "--log", "--mc-samples", "--max-components", "--deadline-ms",
                          "--timeout-ms", "--seed", "--model"},
                   &flags, &error))
    return usage_error(error);
  hgp::ArmPlayOptions options;
  options.lcm_url = flags.count("--lcm-url") ? flags["--lcm-url"]
                                             : "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
  if (flags.count("--request-at") && !parse_step_list(flags["--request-at"], &options.request_at))
    return usage_error("--request-at needs a comma-separated list of steps, got '" + flags["--request-at"] + "'");
  const std::pair<const char*, int*> ints[] = {{"--horizon", &options.horizon},
                                               {"--mc-samples", &options.mc_samples},
                                               {"--max-components", &options.max_components},
                                               {"--deadline-ms", &options.deadline_ms},
                                               {"--timeout-ms", &options.timeout_ms}};
  for (const auto& [name, value] : ints)
    if (flags.count(name) && !parse_int(flags[name], 1, 100000000, value))
      return usage_error(std::string(name) + " must be a positive integer, got '" + flags[name] + "'");
  if (flags.count("--gain-scale") && !parse_positive(flags["--gain-scale"], &options.gain_scale))
    return usage_error("--gain-scale must be positive, got '" + flags["--gain-scale"] + "'");
  if (flags.count("--speed") && !parse_positive(flags["--speed"], &options.speed))
    return usage_error("--speed must be positive, got '" + flags["--speed"] + "'");
  if (flags.count("--seed") && !parse_seed(flags["--seed"], &options.seed))
    return usage_error("--seed must be an unsigned 64-bit integer, got '" + flags["--seed"] + "'");
  options.model_path = flags.count("--hgp-model") ? flags["--hgp-model"] : "";
  options.log_path = flags.count("--log") ? flags["--log"] : "";
  const std::string model_path =
      flags.count("--model") ? flags["--model"] : hgp::default_arm_model_path();

  hgp::ArmModel model;
  hgp::ArmPlayReport report;
  if (!hgp::load_arm_model(model_path, &model, &error) ||
      !hgp::run_arm_play(model, hgp::ArmParams(), options, &report, &error)) {
    std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
    return 1;
  }
  std::fputs(hgp::format_arm_play_report(report).c_str(), stdout);
  if (!options.log_path.empty()) std::printf("wrote %s\n", options.log_path.c_str());
  for (const auto& r : report.requests)
    if (r.status == "no reply") return 3;
  return 0;
}

int run_arm(const std::vector<std::string>& all_args) {
  // --play is a switch; everything else is --name VALUE.
  std::vector<std::string> args;
  bool play = false;
  for (const auto& a : all_args) {
    if (a == "--play")
      play = true;
    else
      args.push_back(a);
  }
  if (play) return run_arm_play(args);
  std::map<std::string, std::string> flags;
  std::string error;
  if (!parse_flags(args, {"--out", "--seed", "--model", "--policy", "--trials"}, &flags, &error))
    return usage_error(error);
  if (!flags.count("--out") || flags["--out"].empty()) return usage_error("--out DIR is required");
  std::uint64_t seed = 1;
  if (flags.count("--seed") && !parse_seed(flags["--seed"], &seed))
    return usage_error("--seed must be an unsigned 64-bit integer, got '" + flags["--seed"] + "'");
  const std::string model_path =
      flags.count("--model") ? flags["--model"] : hgp::default_arm_model_path();
  const std::string& out = flags["--out"];

  hgp::ArmModel model;
  const hgp::ArmParams params;
  if (flags.count("--policy")) {
    PolicyRun run;
    if (const int code = parse_policy_run(
            flags, {"arm", hgp::kArmStateDim, hgp::kArmDof, params.horizon, params.dt}, &run))
      return code;
    std::vector<hgp::ArmTrial> trials;
    int clipped = 0;
    if (!hgp::load_arm_model(model_path, &model, &error) ||
        !hgp::simulate_arm_policy(model, params, run.policy, run.trials, seed, &trials, &clipped, &error) ||
        !hgp::write_trial_csv(run.csv_path, hgp::arm_trial_set(trials), &error)) {
      std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
      return 1;
    }
    int platform = 0, edge = 0;
    for (const auto& trial : trials) {
      platform += trial.platform_contact_step >= 0;
      edge += trial.edge_contact_step >= 0;
    }
    std::printf("hgp-sim arm --policy %s: %zu trials (seed %llu), %d touched the platform, %d the plate's edge, "
                "%d torques clipped; wrote %s\n",
                flags["--policy"].c_str(), trials.size(), static_cast<unsigned long long>(seed), platform, edge,
                clipped, run.csv_path.c_str());
    return 0;
  }
  if (flags.count("--trials")) return usage_error("--trials needs --policy FILE");
  hgp::ArmData data;
  if (!hgp::load_arm_model(model_path, &model, &error) ||
      !hgp::generate_arm_data(model, params, seed, &data, &error) ||
      !hgp::write_arm_data(data, out, &error) ||
      !hgp::write_arm_tip_cost(model, params, data.plan, out, &error)) {
    std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
    return 1;
  }

  std::printf("hgp-sim arm: seed %llu, model %s, %d rows per trial, wrote %s\n",
              static_cast<unsigned long long>(seed), model_path.c_str(), params.horizon + 1,
              out.c_str());
  std::printf("  %-14s %3zu trials (gain scale 1)\n", "D15_train.csv", data.d15_train.size());
  std::printf("  %-14s %3zu trials (D15 + 5 each at P-gain scale 1.02 0.98 1.05 0.95 1.10)\n",
              "D40_train.csv", data.d40_train.size());
  std::printf("  %-14s %3zu trials (gain scale %g; D40_test.csv is identical)\n", "D15_test.csv",
              data.test.size(), params.test_gain_scale);
  std::printf("  %-14s horizon %d, dt %g s, policy u = K x + k_t + e_t (the test controller)\n",
              "scenario.json", params.horizon, params.dt);
  std::printf("  %-14s the same for D15_train's controller (gain scale 1): the one to score its trials\n"
              "  %-14s by (hgp-train fit --select)\n",
              "train_scenario.json", "");
  std::printf("  %-14s the peg tip's error along the reference, in cm^2, as a quadratic cost over the state\n",
              "tip_cost.json");
  std::printf("  contact steps per trial (first row after the peg touches; time in s):\n");
  const std::pair<const char*, const std::vector<hgp::ArmTrial>*> sets[] = {
      {"D40_train", &data.d40_train}, {"test", &data.test}};
  for (const auto& [name, trials] : sets)
    for (size_t i = 0; i < trials->size(); ++i) {
      const hgp::ArmTrial& trial = (*trials)[i];
      std::printf("    %-9s %2zu  scale %.2f  platform %3d (%.3f)  edge %3d (%.3f)  max pen. %.2f mm\n",
                  name, i, trial.gain_scale, trial.platform_contact_step,
                  trial.platform_contact_time, trial.edge_contact_step, trial.edge_contact_time,
                  1e3 * trial.max_penetration);
    }
  std::printf("  simulated %zu trials in %.2f s\n", data.d40_train.size() + data.test.size(),
              data.sim_seconds);
  return 0;
}

int run_arm_plot(const std::vector<std::string>& args) {
  std::map<std::string, std::string> flags;
  std::string error;
  if (!parse_flags(args, {"--rollout", "--test", "--out", "--joint", "--model", "--python"}, &flags, &error))
    return usage_error(error);
  for (const char* name : {"--rollout", "--test", "--out"})
    if (!flags.count(name)) return usage_error(std::string(name) + " is required");
  int joint = -1;
  if (flags.count("--joint") && !parse_int(flags["--joint"], 0, hgp::kArmDof - 1, &joint))
    return usage_error("--joint must be 0..6, got '" + flags["--joint"] + "'");
  const std::string model_path =
      flags.count("--model") ? flags["--model"] : hgp::default_arm_model_path();
  const std::string python = flags.count("--python") ? flags["--python"] : HGP_PYTHON3;

  if (!hgp::check_output_path(flags["--out"], &error) ||
      !hgp::check_output_path(flags["--out"] + ".json", &error))
    return std::fprintf(stderr, "hgp-sim: %s\n", error.c_str()), 1;
  nlohmann::json rollout;
  {
    std::string text;
    if (!hgp::read_input_file(flags["--rollout"], kMaxRolloutJsonBytes, &text, &error))
      return std::fprintf(stderr, "hgp-sim: %s\n", error.c_str()), 1;
    rollout = nlohmann::json::parse(text, nullptr, false);
    if (rollout.is_discarded())
      return std::fprintf(stderr, "hgp-sim: %s is not JSON\n", flags["--rollout"].c_str()), 1;
  }
  hgp::TrialSet test;
  hgp::ArmModel model;
  nlohmann::json data;
  if (!hgp::read_trial_csv(flags["--test"], &test, &error) ||
      !hgp::load_arm_model(model_path, &model, &error) ||
      !hgp::arm_plot_data(model, rollout, test, joint, &data, &error)) {
    std::fprintf(stderr, "hgp-sim: %s\n", error.c_str());
    return 1;
  }
  const std::string png = flags["--out"], data_path = png + ".json";
  if (!hgp::write_output_file(data_path, data.dump(), &error))
    return std::fprintf(stderr, "hgp-sim: %s\n", error.c_str()), 1;
  // plot_arm.py writes a temporary next to the PNG, renamed over it only when it succeeded.
  hgp::OutputFile png_file;
  if (!png_file.open(png, &error)) return std::fprintf(stderr, "hgp-sim: %s\n", error.c_str()), 1;
  const std::string command = "'" + python + "' '" + hgp::data_file("scripts/plot_arm.py") + "' '" +
                              data_path + "' '" + png_file.temporary_path() + "'";
  if (std::system(command.c_str()) != 0) {
    std::fprintf(stderr, "hgp-sim: plot_arm.py failed (data in %s)\n", data_path.c_str());
    return 1;
  }
  if (!png_file.commit(&error)) return std::fprintf(stderr, "hgp-sim: %s\n", error.c_str()), 1;
  std::printf("hgp-sim arm-plot: joint %d velocity, %zu steps, wrote %s and %s\n", data["joint"].get<int>(),
              data["t"].size(), png.c_str(), data_path.c_str());
  return 0;
}

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>& args);
};

// Subcommands.
const Command kCommands[] = {
    {"sliding-mass", run_sliding_mass},
    {"arm", run_arm},
    {"arm-plot", run_arm_plot},
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  if (args.empty()) return usage_error("missing COMMAND");
  for (const Command& command : kCommands)
    if (args[0] == command.name)
      return command.run(std::vector<std::string>(args.begin() + 1, args.end()));
  return usage_error("unknown command '" + args[0] + "'");
}
