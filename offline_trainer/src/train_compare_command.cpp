// train_compare_command.cpp - hgp-train compare: the methods' predictions against the test
// trials in one figure (the paper's Fig. 4b / 6b); the work is in method_comparison.hpp.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "eval_runner.hpp"
#include "flag_parser.hpp"
#include "input_file.hpp"
#include "method_comparison.hpp"
#include "output_file.hpp"
#include "plot_script.hpp"

// HGP_PYTHON3 (Debian's interpreter, with matplotlib) comes from CMake.

namespace hgp {
namespace {

constexpr uint64_t kMaxReportJsonBytes = uint64_t(256) << 20;

constexpr const char* kCompareUsage =
    "usage: hgp-train compare --test TEST.csv --json A.json --json B.json ... --plot OUT.png [options]\n"
    "\n"
    "Draws every method's long-term prediction against the test trials, one panel per state\n"
    "dimension (the paper's Fig. 4b / 6b): per step the mean and 2-sigma band of the most likely\n"
    "component (the one RMSE scores), from the JSON that hgp-train eval --json or\n"
    "hgp-train baseline ... --json wrote. Prints each method's NLL and RMSE.\n"
    "\n"
    "options:\n"
    "  --test PATH      test trials CSV the JSONs were scored on (required)\n"
    "  --json PATH      one method's eval/baseline JSON; give it once per method (required)\n"
    "  --label NAME     a legend name per --json, in the same order (default: the JSON's method)\n"
    "  --plot PATH.png  the figure (required); its data go to PATH.png.json\n"
    "  --dims 0,1,...   state dimensions to draw (default: all of them, at most the first 4)\n";

int fail_compare(const std::string& message) {
  std::fprintf(stderr, "hgp-train compare: %s\n", message.c_str());
  return 2;
}

bool parse_dims(const std::string& text, std::vector<int>* dims, std::string* error) {
  std::stringstream in(text);
  std::string word;
  while (std::getline(in, word, ',')) {
    char* end = nullptr;
    const long d = std::strtol(word.c_str(), &end, 10);
    if (word.empty() || *end != '\0' || d < 0 || d > 1000) {
      *error = "--dims needs comma-separated dimension indices, got '" + text + "'";
      return false;
    }
    dims->push_back(int(d));
  }
  if (dims->empty()) {
    *error = "--dims needs at least one dimension";
    return false;
  }
  return true;
}

}  // namespace

int run_compare_command(int argc, char** argv) {
  FlagParser flags(argc, argv);
  if (flags.help_requested()) {
    std::fputs(kCompareUsage, stdout);
    return 0;
  }
  std::string test_path, plot_path, dims_text;
  std::vector<std::string> json_paths, labels;
  if (!flags.get_string("test", &test_path) || !flags.get_strings("json", &json_paths) ||
      !flags.get_strings("label", &labels) || !flags.get_string("plot", &plot_path) ||
      !flags.get_string("dims", &dims_text) || !flags.finish())
    return fail_compare(flags.error());
  if (test_path.empty()) return fail_compare("--test TEST.csv is required");
  if (json_paths.empty()) return fail_compare("--json A.json is required (once per method)");
  if (plot_path.empty()) return fail_compare("--plot OUT.png is required");
  if (!labels.empty() && labels.size() != json_paths.size())
    return fail_compare(std::to_string(labels.size()) + " --label for " + std::to_string(json_paths.size()) + " --json");
  std::string error;
  if (!check_output_path(plot_path, &error) || !check_output_path(plot_path + ".json", &error)) return fail_compare(error);
  std::vector<int> dims;
  if (!dims_text.empty() && !parse_dims(dims_text, &dims, &error)) return fail_compare(error);

  std::vector<MethodTrack> methods;
  double dt = 0;
  for (size_t k = 0; k < json_paths.size(); ++k) {
    std::string text;
    if (!read_input_file(json_paths[k], kMaxReportJsonBytes, &text, &error)) return fail_compare(error);
    const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
    if (doc.is_discarded()) return fail_compare(json_paths[k] + " is not JSON");
    MethodTrack track;
    if (!method_track(doc, json_paths[k], &track, &error)) return fail_compare(error);
    const double doc_dt = doc["scenario"].value("dt", 0.0);
    if (!(doc_dt > 0)) return fail_compare(json_paths[k] + ": scenario.dt must be > 0");
    if (k > 0 && doc_dt != dt)
      return fail_compare(json_paths[k] + " has dt " + std::to_string(doc_dt) + ", " + json_paths[0] + " " + std::to_string(dt));
    dt = doc_dt;
    if (!labels.empty()) track.label = labels[k];
    methods.push_back(std::move(track));
  }
  TrialSet test;
  if (!read_trial_csv(test_path, &test, &error)) return fail_compare(error);
  if (dims.empty())
    for (int d = 0; d < std::min(test.n_x, 4); ++d) dims.push_back(d);
  const size_t slash = test_path.find_last_of('/');
  const std::string title = slash == std::string::npos ? test_path : test_path.substr(slash + 1);
  nlohmann::json data;
  if (!comparison_plot_data(methods, dims, dt, test, title, &data, &error)) return fail_compare(error);

  std::printf("%-16s %10s %10s\n", "method", "NLL", "RMSE");
  for (const MethodTrack& m : methods) std::printf("%-16s %10.3f %10.4f\n", m.label.c_str(), m.nll, m.rmse);
  const std::string data_path = plot_path + ".json";
  if (!write_json_file(data_path, data, &error) || !run_plot_script(HGP_PYTHON3, "plot_compare.py", data_path, plot_path, &error))
    return fail_compare(error);
  std::printf("wrote %s\n", plot_path.c_str());
  return 0;
}

}  // namespace hgp
