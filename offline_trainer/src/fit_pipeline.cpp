// fit_pipeline.cpp - Algorithm 1 (see fit_pipeline.hpp).
#include "fit_pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <sstream>

#include "elapsed_time.hpp"
#include "gp_export.hpp"

namespace hgp {

namespace {

using Clock = std::chrono::steady_clock;
// Targets dx = x_{t+1} - x_t (n x n_x, column-major) from gather_pairs' arrays.
std::vector<double> state_differences(const std::vector<double>& inputs, const std::vector<double>& next,
                                      int n_in, int n_x) {
  const size_t n = next.size() / size_t(n_x);
  std::vector<double> dx(next.size());
  for (int d = 0; d < n_x; ++d)
    for (size_t a = 0; a < n; ++a) dx[size_t(d) * n + a] = next[size_t(d) * n + a] - inputs[a * size_t(n_in) + size_t(d)];
  return dx;
}

// A GP that ignores its input: constant mean, variance signal_var + noise_var. The form
// the runtime needs for a mode seen without a single self pair (one inducing point with
// weight 0; chol_b = 1 makes var = signal_var exactly).
GpSpec constant_gp(int n_in, const std::vector<double>& mean, const std::vector<double>& variance,
                   const std::vector<double>& centre) {
  GpSpec g;
  g.n_in = n_in;
  g.n_out = int32_t(mean.size());
  g.n_inducing = 1;
  for (int d = 0; d < g.n_out; ++d) {
    g.output_mean.push_back(mean[size_t(d)]);
    g.signal_var.push_back(variance[size_t(d)]);
    g.noise_var.push_back(std::max(1e-2 * variance[size_t(d)], 1e-12));
    for (int i = 0; i < n_in; ++i) g.lengthscale.push_back(1.0);
    g.inducing.insert(g.inducing.end(), centre.begin(), centre.end());
    g.weights.push_back(0.0);
    g.chol_kuu.push_back(std::sqrt(variance[size_t(d)]));
    g.chol_b.push_back(1.0);
  }
  return g;
}

// Mean and population variance of each column of a (n x cols) column-major block.
void column_moments(const std::vector<double>& values, size_t n, int cols, std::vector<double>* mean,
                    std::vector<double>* variance) {
  mean->assign(size_t(cols), 0.0);
  variance->assign(size_t(cols), 0.0);
  if (n == 0) return;
  for (int c = 0; c < cols; ++c) {
    double s = 0, s2 = 0;
    for (size_t a = 0; a < n; ++a) s += values[size_t(c) * n + a];
    const double m = s / double(n);
    for (size_t a = 0; a < n; ++a) s2 += (values[size_t(c) * n + a] - m) * (values[size_t(c) * n + a] - m);
    (*mean)[size_t(c)] = m;
    (*variance)[size_t(c)] = s2 / double(n);
  }
}

// Fixed hyperparameters for a mode with too few self pairs to learn them: lengthscales
// from the spread of every pair leaving the mode (as for rare resets), signal variance of
// dx over the mode's pairs (or, with fewer than two, over all pairs).
GpBuildInput fixed_mode_build_input(const TrialSet& data, const TransitionTable& table, int mode,
                                    const std::vector<double>& inputs, const std::vector<double>& dx,
                                    double noise_fraction) {
  const int n_x = data.n_x, n_in = data.n_x + data.n_u;
  std::vector<StepRef> leaving = table.self_pairs[size_t(mode)];
  for (const TransitionEntry& t : table.transitions)
    if (t.from == mode) leaving.insert(leaving.end(), t.samples.begin(), t.samples.end());
  if (leaving.size() < 2) leaving = table.pairs;
  std::vector<double> leaving_inputs, leaving_next;
  gather_pairs(data, leaving, &leaving_inputs, &leaving_next);
  const size_t n_leaving = leaving.size();
  std::vector<double> dx_source = state_differences(leaving_inputs, leaving_next, n_in, n_x);
  std::vector<double> dx_mean, dx_var, in_mean, in_var;
  const size_t n = dx.size() / size_t(n_x);
  column_moments(n >= 2 ? dx : dx_source, n >= 2 ? n : n_leaving, n_x, &dx_mean, &dx_var);
  // Inputs are (n_in x n) column-major: transpose into (n x n_in) for column_moments.
  std::vector<double> transposed(n_leaving * size_t(n_in));
  for (size_t a = 0; a < n_leaving; ++a)
    for (int i = 0; i < n_in; ++i) transposed[size_t(i) * n_leaving + a] = leaving_inputs[a * size_t(n_in) + size_t(i)];
  column_moments(transposed, n_leaving, n_in, &in_mean, &in_var);

  GpBuildInput input;
  input.n_in = n_in;
  input.n_out = n_x;
  input.n_train = int(n);
  input.inputs = inputs.data();
  input.targets = dx.data();
  input.output_mean = dx_mean;
  for (int d = 0; d < n_x; ++d) {
    GpHyper h;
    for (int i = 0; i < n_in; ++i) h.lengthscale.push_back(in_var[size_t(i)] > 0 ? std::sqrt(in_var[size_t(i)]) : 1.0);
    h.signal_var = std::max(dx_var[size_t(d)], 1e-12);
    h.noise_var = std::max(noise_fraction * h.signal_var, 1e-12);
    input.hyper.push_back(h);
  }
  input.n_inducing = int(n);
  return input;
}

// The old GP a job of the new fit starts from (warm_start.hpp, step 2), or nullptr: job k is
// mode k (k < n_modes) or transition k - n_modes of the new table.
const GpWarmStart* matched_gp(const WarmStart& warm, const std::vector<int>& match, const TransitionTable& table,
                              int n_modes, size_t k) {
  if (k < size_t(n_modes)) return match[k] >= 0 ? &warm.mode_gp[size_t(match[k])] : nullptr;
  const TransitionEntry& entry = table.transitions[k - size_t(n_modes)];
  const int from = match[size_t(entry.from)], to = match[size_t(entry.to)];
  if (from < 0 || to < 0 || from == to) return nullptr;
  for (size_t t = 0; t < warm.transition.size(); ++t)
    if (warm.transition[t] == std::make_pair(from, to)) return &warm.reset_gp[t];
  return nullptr;
}

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return text;
}

}  // namespace

std::vector<std::vector<int32_t>> labels_per_trial(const std::vector<int>& flat, const std::vector<int>& trial_lengths) {
  std::vector<std::vector<int32_t>> out;
  size_t at = 0;
  for (int length : trial_lengths) {
    out.emplace_back(flat.begin() + long(at), flat.begin() + long(at + size_t(length)));
    at += size_t(length);
  }
  return out;
}

bool fit_modes(const TrialSet& data, const FitOptions& options, FitReport* report, std::string* error,
               const FitProgressFn& say) {
  auto stage = Clock::now();
  const Eigen::MatrixXd cluster_rows = clustering_input(data);
  if (say)
    say("cluster: DPGMM on " + std::to_string(cluster_rows.rows()) + " x " + std::to_string(cluster_rows.cols()) +
        (data.n_f > 0 ? " features" : " states") + ", kmax " + std::to_string(options.dpgmm.kmax) + ", alpha " +
        std::to_string(options.dpgmm.alpha) + ", " + std::to_string(options.dpgmm.n_init) + " initialisations");
  DpgmmOptions dpgmm = options.dpgmm;
  const WarmStart* warm = options.warm_start;
  if (warm) {  // the old guard's labels as the one initialisation
    dpgmm.initial_labels = warm->row_labels;
    for (int& label : dpgmm.initial_labels) label = std::min(label, dpgmm.kmax - 1);
    dpgmm.n_init = 1;
    if (say) say("cluster: warm start from " + warm->path + " (" + std::to_string(warm->n_modes) + " modes)");
  }
  if (!fit_dpgmm(cluster_rows, dpgmm, &report->dpgmm, error)) {
    *error = "clustering: " + *error;
    return false;
  }
  std::vector<int> labels = report->dpgmm.labels;
  const std::vector<int> lengths = trial_lengths(data);
  if (!postprocess_labels(options.postprocess, report->dpgmm.log_responsibility, lengths, &labels,
                          &report->postprocess, error)) {
    *error = "label clean-up: " + *error;
    return false;
  }
  const int n_modes = *std::max_element(labels.begin(), labels.end()) + 1;
  if (warm) report->warm_mode_match = match_modes(warm->row_labels, labels, warm->n_modes, n_modes);
  report->timings.cluster = seconds_since(stage);
  if (say)
    say("cluster: " + std::to_string(report->dpgmm.n_clusters) + " clusters, " + std::to_string(n_modes) +
        " modes after clean-up (" + std::to_string(report->timings.cluster) + " s)");

  stage = Clock::now();
  if (!build_transition_table(labels_per_trial(labels, lengths), n_modes, options.transitions, &report->table, error)) {
    *error = "transition table: " + *error;
    return false;
  }
  report->n_trials = int32_t(data.trials.size());
  report->n_modes = n_modes;
  report->n_pairs = report->table.n_pairs;
  report->n_transitions = int32_t(report->table.transitions.size());
  report->timings.table = seconds_since(stage);
  return true;
}

bool fit_gps(const TrialSet& data, const FitOptions& options, const TransitionTable& table,
             const std::vector<int>& warm_mode_match, FittedGps* out, std::string* error,
             const FitProgressFn& progress) {
  const auto start = Clock::now();
  std::mutex progress_mutex;  // train_gps reports from its pool's threads
  auto say = [&](const std::string& line) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(line);
  };
  const int n_x = data.n_x, n_in = data.n_x + data.n_u;
  const int n_modes = int(table.self_pairs.size());
  const WarmStart* warm = options.warm_start;
  struct GpJob {
    std::vector<double> inputs, targets;
    GpDataset set;
    bool learned = true;
  };
  std::vector<GpJob> jobs(size_t(n_modes) + table.transitions.size());
  out->mode_fixed.assign(size_t(n_modes), false);
  out->warm_gps = 0;
  for (int i = 0; i < n_modes; ++i) {
    GpJob& job = jobs[size_t(i)];
    std::vector<double> next;
    gather_pairs(data, table.self_pairs[size_t(i)], &job.inputs, &next);
    job.targets = state_differences(job.inputs, next, n_in, n_x);
    job.set = GpDataset{n_in, n_x, int(table.self_pairs[size_t(i)].size()), job.inputs.data(), job.targets.data(),
                        "mode " + std::to_string(i)};
    job.learned = job.set.n >= options.min_learned_mode_pairs;
    out->mode_fixed[size_t(i)] = !job.learned;
  }
  for (size_t t = 0; t < table.transitions.size(); ++t) {
    const TransitionEntry& entry = table.transitions[t];
    GpJob& job = jobs[size_t(n_modes) + t];
    gather_pairs(data, entry.samples, &job.inputs, &job.targets);
    job.set = GpDataset{n_in, n_x, entry.count, job.inputs.data(), job.targets.data(),
                        "reset " + std::to_string(entry.from) + "->" + std::to_string(entry.to)};
    job.learned = entry.fit == ResetFit::kLearned;
  }
  std::vector<GpDataset> learned_sets;
  std::vector<size_t> learned_job;
  std::vector<const GpWarmStart*> learned_warm;
  for (size_t k = 0; k < jobs.size(); ++k)
    if (jobs[k].learned) {
      learned_sets.push_back(jobs[k].set);
      learned_job.push_back(k);
      learned_warm.push_back(warm ? matched_gp(*warm, warm_mode_match, table, n_modes, k) : nullptr);
      out->warm_gps += learned_warm.back() != nullptr;
    }
  say("gp: training " + std::to_string(learned_sets.size()) + " GPs (" + std::to_string(n_modes) + " modes, " +
      std::to_string(table.transitions.size()) + " reset maps) x " + std::to_string(n_x) + " outputs on " +
      std::to_string(options.gp.threads) + " threads, sparse above " + std::to_string(options.gp.max_inducing) +
      " points" + (options.gp.shared_kernel ? ", one kernel per GP" : ""));
  auto on_gp_progress = [&](const GpProgress& p) {
    if (std::string(p.stage) != "done") return;
    char line[256];
    std::snprintf(line, sizeof(line), "gp: %s output %d done, NLML %.4g", learned_sets[size_t(p.gp)].name.c_str(),
                  p.output, p.value);
    say(line);
  };
  std::vector<TrainedGp> trained =
      train_gps(learned_sets, options.gp, progress ? GpProgressFn(on_gp_progress) : GpProgressFn(), learned_warm);
  out->mode_gps.assign(size_t(n_modes), TrainedGp{});
  out->reset_gps.assign(table.transitions.size(), TrainedGp{});
  out->specs.assign(jobs.size(), GpSpec{});
  std::vector<GpSpec>& specs = out->specs;
  for (size_t k = 0; k < trained.size(); ++k) {
    const size_t job = learned_job[k];
    if (!trained[k].ok()) {
      std::string why;
      for (const TrainedGpOutput& o : trained[k].outputs)
        if (!o.ok) why = o.message;
      *error = jobs[job].set.name + ": GP training failed: " + why;
      return false;
    }
    if (!export_gp_spec(jobs[job].set, trained[k], &specs[job], error, options.gp.exact_export_jitter)) {
      *error = jobs[job].set.name + ": " + *error;
      return false;
    }
    (job < size_t(n_modes) ? out->mode_gps[job] : out->reset_gps[job - size_t(n_modes)]) = trained[k];
  }
  // Modes and resets with too few pairs: fixed hyperparameters, conditioned on what there is.
  for (size_t job = 0; job < jobs.size(); ++job) {
    if (jobs[job].learned) continue;
    GpJob& j = jobs[job];
    GpBuildInput input;
    if (job < size_t(n_modes)) {
      input = fixed_mode_build_input(data, table, int(job), j.inputs, j.targets, options.transitions.fixed_noise_fraction);
    } else {
      FixedResetHyper fixed;
      if (!fixed_reset_hyperparameters(table, int32_t(job - size_t(n_modes)), data, options.transitions, &fixed, error))
        return false;
      input.n_in = n_in;
      input.n_out = n_x;
      input.n_train = j.set.n;
      input.inputs = j.inputs.data();
      input.targets = j.targets.data();
      input.output_mean = fixed.output_mean;
      input.hyper = fixed.hyper;
      input.n_inducing = j.set.n;
    }
    if (input.n_train == 0) {
      std::vector<double> variance, centre(size_t(n_in), 0.0);
      for (const GpHyper& h : input.hyper) variance.push_back(h.signal_var);
      specs[job] = constant_gp(n_in, input.output_mean, variance, centre);
    } else if (!build_gp_spec(input, &specs[job], error)) {
      *error = j.set.name + " (fixed hyperparameters): " + *error;
      return false;
    }
    say("gp: " + j.set.name + " has " + std::to_string(j.set.n) + " pairs: fixed data-derived hyperparameters");
  }
  out->seconds = seconds_since(start);
  return true;
}

bool fit_guard(const TrialSet& data, const FitOptions& options, const TransitionTable& table, SvmSpec* guard,
               GuardReport* report, LibsvmGuard* libsvm_guard, std::string* error, const FitProgressFn& say) {
  std::vector<double> guard_inputs;
  gather_pairs(data, table.pairs, &guard_inputs, nullptr);
  const GuardData guard_data{data.n_x + data.n_u, table.n_pairs, guard_inputs.data(), table.next_mode.data()};
  GuardTrainOptions guard_options = options.guard;
  const WarmStart* warm = options.warm_start;
  if (warm) centre_guard_grid(*warm, &guard_options);
  if (say)
    say("guard: grid search over C and gamma on " + std::to_string(table.n_pairs) + " pairs" +
        (guard_options.log2_c.size() == 3 && warm ? " (around the warm start's)" : ""));
  if (!train_guard(guard_data, guard_options, guard, report, error, libsvm_guard)) {
    if (error->rfind("guard", 0) != 0) *error = "guard: " + *error;
    return false;
  }
  return true;
}

void assemble_model(const TrialSet& data, const FitOptions& options, const TransitionTable& table,
                    const std::vector<GpSpec>& specs, const GuardReport& guard, int32_t warm_gps, ModelSpec* model) {
  const int n_x = data.n_x, n_u = data.n_u;
  const int n_modes = int(table.self_pairs.size());
  model->n_x = n_x;
  model->n_u = n_u;
  model->name = options.name.substr(0, 63);
  model->state_names.clear();
  model->action_names.clear();
  for (int d = 0; d < n_x; ++d) model->state_names.push_back("x" + std::to_string(d));
  for (int d = 0; d < n_u; ++d) model->action_names.push_back("u" + std::to_string(d));
  model->mode_gp.assign(specs.begin(), specs.begin() + n_modes);
  model->mode_points.clear();
  for (int i = 0; i < n_modes; ++i) model->mode_points.push_back(int32_t(table.self_pairs[size_t(i)].size()));
  model->initial_mode_prob = table.initial_mode_prob;
  model->transitions.clear();
  for (size_t t = 0; t < table.transitions.size(); ++t) {
    TransitionSpec spec;
    spec.from = table.transitions[t].from;
    spec.to = table.transitions[t].to;
    spec.count = table.transitions[t].count;
    spec.reset = specs[size_t(n_modes) + t];
    model->transitions.push_back(std::move(spec));
  }
  std::ostringstream provenance;
  provenance << "hgp-train " HGP_VERSION << "; date " << now_utc() << "; data " << options.data_path << " (" << data.trials.size()
             << " trials, " << table.n_pairs << " pairs, clustering on " << (data.n_f > 0 ? "features" : "states")
             << "); dpgmm kmax " << options.dpgmm.kmax << " alpha " << options.dpgmm.alpha << " n_init "
             << options.dpgmm.n_init << " seed " << options.dpgmm.seed << "; min_cluster_size "
             << options.postprocess.min_cluster_size << " max_glitch " << options.postprocess.max_glitch_length
             << "; gp inducing " << options.gp.max_inducing << " (VFE above) iterations " << options.gp.max_iterations
             << " restart_iterations " << options.gp.restart_iterations << " joint_iterations "
             << options.gp.joint_iterations
             << " kernel " << (options.gp.shared_kernel ? "shared" : "per-output")
             << "; min_learned_samples " << options.transitions.min_learned_samples << " min_learned_mode_pairs "
             << options.min_learned_mode_pairs << "; guard C " << guard.c << " gamma " << guard.gamma
             << " cv_accuracy " << guard.cv_accuracy;
  if (options.warm_start) provenance << "; warm start " << options.warm_start->path << " (" << warm_gps << " GPs from it)";
  model->provenance = provenance.str();
}

bool fit_hybrid_model(const TrialSet& data, const FitOptions& options, ModelSpec* model, FitReport* report,
                      std::string* error, const FitProgressFn& progress) {
  const auto start = Clock::now();
  std::mutex progress_mutex;
  FitProgressFn say;
  if (progress)
    say = [&](const std::string& line) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(line);
    };
  if (!validate_trial_set(data, error) || !check_trainable_values(data, error)) return false;
  report->n_trials = int32_t(data.trials.size());

  // 1-2. Modes: DPGMM on the features (or the states), the optional clean-up, the transition
  // table (which pairs train which GP).
  if (!fit_modes(data, options, report, error, say)) return false;
  const TransitionTable& table = report->table;

  // 3. GPs: every learnable mode and reset map in one pool, so both cores stay busy.
  FittedGps gps;
  if (!fit_gps(data, options, table, report->warm_mode_match, &gps, error, say)) return false;
  report->mode_gps = std::move(gps.mode_gps);
  report->reset_gps = std::move(gps.reset_gps);
  report->mode_fixed = std::move(gps.mode_fixed);
  report->warm_gps = gps.warm_gps;
  report->timings.gps = gps.seconds;

  // 4. Guard: every pair (x_t, u_t) -> z_{t+1}.
  auto stage = Clock::now();
  if (!fit_guard(data, options, table, &model->guard, &report->guard, &report->libsvm_guard, error, say)) return false;
  report->timings.guard = seconds_since(stage);

  // 5. The model.
  stage = Clock::now();
  assemble_model(data, options, table, gps.specs, report->guard, report->warm_gps, model);
  report->timings.export_model = seconds_since(stage);
  report->timings.total = seconds_since(start);
  return true;
}

std::string format_fit_report(const FitReport& r) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof(line), "modes %d, transitions %d, trials %d, pairs %d\n", r.n_modes, r.n_transitions,
                r.n_trials, r.n_pairs);
  out << line;
  for (int i = 0; i < r.n_modes; ++i) {
    const TrainedGp& g = r.mode_gps[size_t(i)];
    std::snprintf(line, sizeof(line), "  mode %d: %zu pairs, %s%s\n", i, r.table.self_pairs[size_t(i)].size(),
                  r.mode_fixed[size_t(i)] ? "fixed hyperparameters"
                                          : (g.sparse ? ("sparse VFE, " + std::to_string(g.n_inducing) + " inducing").c_str()
                                                      : "exact GP"),
                  !r.mode_fixed[size_t(i)] && g.shared_kernel ? ", shared kernel" : "");
    out << line;
  }
  for (const TransitionEntry& t : r.table.transitions) {
    std::snprintf(line, sizeof(line), "  transition %d -> %d: %d pairs, reset map %s\n", t.from, t.to, t.count,
                  reset_fit_name(t.fit));
    out << line;
  }
  if (!r.warm_mode_match.empty()) {
    out << "  warm start: new mode <- old mode";
    for (size_t j = 0; j < r.warm_mode_match.size(); ++j)
      out << (j ? ", " : " ") << j << " <- " << (r.warm_mode_match[j] < 0 ? std::string("none") : std::to_string(r.warm_mode_match[j]));
    out << "; " << r.warm_gps << " GPs started from the old model\n";
  }
  out << format_guard_report(r.guard);
  std::snprintf(line, sizeof(line),
                "times: cluster %.2f s, table %.2f s, GPs %.2f s, guard %.2f s, model %.2f s, total %.2f s\n",
                r.timings.cluster, r.timings.table, r.timings.gps, r.timings.guard, r.timings.export_model,
                r.timings.total);
  out << line;
  return out.str();
}

}  // namespace hgp
