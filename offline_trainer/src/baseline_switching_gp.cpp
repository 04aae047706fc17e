// baseline_switching_gp.cpp - per-mode GPs switched by the guard, particles (see the header).
#include "baseline_switching_gp.hpp"

#include <algorithm>
#include <chrono>
#include <map>

#include "baseline_gp.hpp"
#include "elapsed_time.hpp"
#include "gp_export.hpp"

namespace hgp {

std::vector<int32_t> switching_pair_modes(const TrialSet& set, const std::vector<int>& row_labels,
                                          int min_mode_pairs, std::vector<int>* pairs_per_mode) {
  std::vector<int32_t> next, current;
  size_t row = 0;
  for (const Trial& trial : set.trials) {
    for (int t = 0; t + 1 < trial.steps(); ++t) {
      current.push_back(row_labels[row + size_t(t)]);
      next.push_back(row_labels[row + size_t(t) + 1]);
    }
    row += size_t(trial.steps());
  }
  std::map<int32_t, int> count;
  for (int32_t j : next) ++count[j];
  int32_t largest = next.empty() ? 0 : next[0];
  for (const auto& [mode, n] : count)
    if (n > count[largest]) largest = mode;
  auto big = [&](int32_t mode) { return count.count(mode) && count[mode] >= min_mode_pairs; };
  for (size_t a = 0; a < next.size(); ++a)
    if (!big(next[a])) next[a] = big(current[a]) ? current[a] : largest;
  // Renumber in order of first appearance.
  std::map<int32_t, int32_t> renumber;
  pairs_per_mode->clear();
  for (int32_t& j : next) {
    const auto found = renumber.emplace(j, int32_t(renumber.size()));
    j = found.first->second;
    if (size_t(j) == pairs_per_mode->size()) pairs_per_mode->push_back(0);
    ++(*pairs_per_mode)[size_t(j)];
  }
  return next;
}

bool run_switching_gp_baseline(const SwitchingGpBaselineOptions& options, BaselineResult* result,
                               TrialSet* test, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (!check_prediction_options(options.prediction, error)) return false;
  if (options.min_mode_pairs < 2) {
    *error = "--min-mode-pairs must be >= 2";
    return false;
  }
  BaselineInputs inputs;
  PairData pairs;
  if (!load_baseline_training(options.train_path, options.test_path, options.scenario_path, "the switching GP",
                              &inputs, &pairs, error))
    return false;
  if (!check_trainable_values(inputs.train, error)) return false;
  const double load_seconds = seconds_since(start);

  // 1. Modes from hgp-train fit's DPGMM, one per pair (its next state's).
  const auto train_start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  DpgmmResult clusters;
  DpgmmOptions dpgmm = options.dpgmm;
  dpgmm.threads = std::max(1, options.threads);
  if (!fit_dpgmm(clustering_input(inputs.train), dpgmm, &clusters, error)) {
    *error = "clustering: " + *error;
    return false;
  }
  std::vector<int> pairs_per_mode;
  const std::vector<int32_t> mode =
      switching_pair_modes(inputs.train, clusters.labels, options.min_mode_pairs, &pairs_per_mode);
  const int n_modes = int(pairs_per_mode.size());

  // 2. One GP per mode on all of its pairs.
  std::vector<std::vector<double>> mode_inputs(static_cast<size_t>(n_modes)), mode_targets(static_cast<size_t>(n_modes));
  for (int j = 0; j < n_modes; ++j) {
    mode_inputs[size_t(j)].reserve(size_t(pairs_per_mode[size_t(j)]) * pairs.n_in);
    mode_targets[size_t(j)].resize(size_t(pairs_per_mode[size_t(j)]) * pairs.n_out);
  }
  std::vector<int> filled(static_cast<size_t>(n_modes), 0);
  for (int a = 0; a < pairs.n; ++a) {
    const size_t j = size_t(mode[size_t(a)]);
    const double* column = pairs.inputs.data() + size_t(a) * pairs.n_in;
    mode_inputs[j].insert(mode_inputs[j].end(), column, column + pairs.n_in);
    for (int d = 0; d < pairs.n_out; ++d)
      mode_targets[j][size_t(d) * pairs_per_mode[j] + filled[j]] = pairs.targets[size_t(d) * pairs.n + a];
    ++filled[j];
  }
  std::vector<GpDataset> sets;
  for (int j = 0; j < n_modes; ++j)
    sets.push_back(GpDataset{pairs.n_in, pairs.n_out, pairs_per_mode[size_t(j)], mode_inputs[size_t(j)].data(),
                             mode_targets[size_t(j)].data(), "switching GP mode " + std::to_string(j)});
  GpTrainOptions gp_options = options.gp;
  gp_options.threads = std::max(1, options.threads);
  const std::vector<TrainedGp> trained = train_gps(sets, gp_options);
  std::vector<GpSpec> experts(static_cast<size_t>(n_modes));
  for (int j = 0; j < n_modes; ++j) {
    const TrainedGp& g = trained[size_t(j)];
    if (!g.ok()) {
      std::string why;
      for (const TrainedGpOutput& o : g.outputs)
        if (!o.ok) why = o.message;
      *error = sets[size_t(j)].name + ": GP training failed: " + why;
      return false;
    }
    if (!export_gp_spec(sets[size_t(j)], g, &experts[size_t(j)], error, gp_options.exact_export_jitter)) {
      *error = sets[size_t(j)].name + ": " + *error;
      return false;
    }
  }

  // 3. The guard: (x_t, u_t) -> mode.
  GuardTrainOptions guard_options = options.guard;
  guard_options.threads = std::max(1, options.threads);
  const GuardData guard_data{pairs.n_in, pairs.n, pairs.inputs.data(), mode.data()};
  SvmSpec guard_spec;
  GuardReport guard_report;
  LibsvmGuard guard;
  if (!train_guard(guard_data, guard_options, &guard_spec, &guard_report, error, &guard)) {
    if (error->rfind("guard", 0) != 0) *error = "guard: " + *error;
    return false;
  }
  const double train_seconds = seconds_since(train_start);
  const double train_cpu = process_cpu_seconds() - cpu_start;

  // 4. Particles: the guard picks each particle's expert at every step.
  std::vector<long> mode_steps(static_cast<size_t>(n_modes), 0);
  const OneStepModel model = [&](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                                 Eigen::MatrixXd* variance) {
    mean->resize(pairs.n_out, xu.cols());
    variance->resize(pairs.n_out, xu.cols());
    Eigen::VectorXd m, v;
    for (Eigen::Index p = 0; p < xu.cols(); ++p) {
      const Eigen::VectorXd column = xu.col(p);
      int32_t j = guard.predict(column.data());
      if (j < 0 || j >= n_modes) j = 0;  // unreachable: the guard learned labels 0..K-1
      ++mode_steps[size_t(j)];
      predict_gp_spec(experts[size_t(j)], column, &m, &v);
      mean->col(p) = m;
      variance->col(p) = v;
    }
  };
  if (!predict_and_score(model, inputs, "switching-gp", options.train_path, options.test_path,
                         options.scenario_path, options.prediction, result, error))
    return false;
  nlohmann::json modes = nlohmann::json::array();
  long total_steps = 0;
  for (long n : mode_steps) total_steps += n;
  for (int j = 0; j < n_modes; ++j)
    modes.push_back({{"mode", j},
                     {"training_pairs", pairs_per_mode[size_t(j)]},
                     {"kind", trained[size_t(j)].sparse ? "sparse VFE" : "exact"},
                     {"inducing", trained[size_t(j)].n_inducing},
                     {"particle_step_fraction", total_steps ? double(mode_steps[size_t(j)]) / double(total_steps) : 0.0}});
  result->report.details["switching_gp"] = {
      {"dpgmm", {{"kmax", dpgmm.kmax}, {"alpha", dpgmm.alpha}, {"clusters", clusters.n_clusters}}},
      {"min_mode_pairs", options.min_mode_pairs},
      {"modes", modes},
      {"guard", {{"c", guard_report.c}, {"gamma", guard_report.gamma}, {"cv_accuracy", guard_report.cv_accuracy},
                 {"support_vectors", guard_report.n_sv}}}};
  finish_baseline_report(start, load_seconds, train_seconds, train_cpu, &inputs, result, test);
  return true;
}

}  // namespace hgp
