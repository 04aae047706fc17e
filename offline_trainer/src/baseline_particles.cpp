// baseline_particles.cpp - the baselines' shared pairs, particle loop, DPGMM per step, report.
#include "baseline_particles.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>

#include "elapsed_time.hpp"
#include "seed_mix.hpp"

namespace hgp {
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t index) {
  return mix64(seed * kGoldenGamma + index + 1);
}

GpDataset PairData::dataset(const std::string& name) const {
  GpDataset d;
  d.n_in = n_in;
  d.n_out = n_out;
  d.n = n;
  d.inputs = inputs.data();
  d.targets = targets.data();
  d.name = name;
  return d;
}

PairData all_pairs(const TrialSet& set) {
  PairData p;
  p.n_in = set.n_x + set.n_u;
  p.n_out = set.n_x;
  for (const Trial& trial : set.trials) p.n += trial.steps() - 1;
  p.inputs.resize(size_t(p.n_in) * p.n);
  p.targets.resize(size_t(p.n) * p.n_out);
  int a = 0;
  for (const Trial& trial : set.trials)
    for (int t = 0; t + 1 < trial.steps(); ++t, ++a) {
      double* column = p.inputs.data() + size_t(a) * p.n_in;
      for (int i = 0; i < set.n_x; ++i) column[i] = trial.X(t, i);
      for (int i = 0; i < set.n_u; ++i) column[set.n_x + i] = trial.U(t, i);
      for (int d = 0; d < p.n_out; ++d)
        p.targets[size_t(d) * p.n + a] = trial.X(t + 1, d) - trial.X(t, d);
    }
  return p;
}

Eigen::MatrixXd psd_sqrt(const Eigen::MatrixXd& cov) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (cov + cov.transpose()));
  const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal() * eig.eigenvectors().transpose();
}

std::vector<Eigen::MatrixXd> propagate_particles(const OneStepModel& model, const Scenario& scenario,
                                                 int n_particles, std::uint64_t seed,
                                                 Eigen::MatrixXd* variance_median) {
  const int n_x = scenario.n_x, n_u = scenario.n_u, H = scenario.horizon, P = n_particles;
  std::vector<std::mt19937_64> rng;
  rng.reserve(P);
  for (int p = 0; p < P; ++p) rng.emplace_back(mix_seed(seed, std::uint64_t(p)));
  // One distribution per stream too: libstdc++'s normal_distribution caches every second draw.
  std::vector<std::normal_distribution<double>> normal(P, std::normal_distribution<double>(0.0, 1.0));
  auto draw = [&](int p, int size) {
    Eigen::VectorXd z(size);
    for (int i = 0; i < size; ++i) z[i] = normal[p](rng[p]);
    return z;
  };
  const Eigen::MatrixXd x0_root = psd_sqrt(scenario.cov());
  std::vector<Eigen::MatrixXd> noise_root(scenario.policy_steps);
  for (int t = 0; t < scenario.policy_steps; ++t) noise_root[t] = psd_sqrt(scenario.noise_cov(t));

  std::vector<Eigen::MatrixXd> particles(P, Eigen::MatrixXd(H + 1, n_x));
  if (variance_median) *variance_median = Eigen::MatrixXd::Zero(n_x, H + 1);
  Eigen::MatrixXd x(n_x, P), xu(n_x + n_u, P), mean, variance;
  for (int p = 0; p < P; ++p) {
    x.col(p) = scenario.mean() + x0_root * draw(p, n_x);
    particles[p].row(0) = x.col(p).transpose();
  }
  for (int t = 0; t < H; ++t) {
    const int entry = scenario.policy_steps == 1 ? 0 : t;
    for (int p = 0; p < P; ++p) {
      Eigen::VectorXd u = scenario.gain(entry) * x.col(p) + scenario.offset(entry) + noise_root[entry] * draw(p, n_u);
      for (int i = 0; i < n_u; ++i) {
        if (!scenario.u_min.empty()) u[i] = std::max(u[i], scenario.u_min[i]);
        if (!scenario.u_max.empty()) u[i] = std::min(u[i], scenario.u_max[i]);
      }
      xu.col(p) << x.col(p), u;
    }
    model(t, xu, &mean, &variance);
    if (variance_median)
      for (int d = 0; d < n_x; ++d) {
        Eigen::RowVectorXd v = variance.row(d).cwiseMax(0.0);
        std::vector<double> values(v.data(), v.data() + P);
        std::nth_element(values.begin(), values.begin() + P / 2, values.end());
        (*variance_median)(d, t + 1) = values[P / 2];
      }
    for (int p = 0; p < P; ++p) {
      x.col(p) += mean.col(p) + (variance.col(p).array().max(0.0).sqrt() * draw(p, n_x).array()).matrix();
      particles[p].row(t + 1) = x.col(p).transpose();
    }
  }
  return particles;
}

bool load_baseline_inputs(const std::string& train_path, const std::string& test_path,
                          const std::string& scenario_path, BaselineInputs* inputs,
                          std::string* error) {
  if (!read_trial_csv(train_path, &inputs->train, error)) return false;
  if (!read_trial_csv(test_path, &inputs->test, error)) return false;
  if (!read_scenario(scenario_path, &inputs->scenario, error)) return false;
  const Scenario& s = inputs->scenario;
  if (inputs->train.n_x != s.n_x || inputs->train.n_u != s.n_u || inputs->test.n_x != s.n_x) {
    *error = "dimensions differ: training n_x " + std::to_string(inputs->train.n_x) + " n_u " +
             std::to_string(inputs->train.n_u) + ", scenario n_x " + std::to_string(s.n_x) + " n_u " +
             std::to_string(s.n_u) + ", test n_x " + std::to_string(inputs->test.n_x);
    return false;
  }
  return file_checksum(train_path, &inputs->train_checksum, error);
}

bool load_baseline_training(const std::string& train_path, const std::string& test_path,
                            const std::string& scenario_path, const std::string& model,
                            BaselineInputs* inputs, PairData* pairs, std::string* error) {
  if (!load_baseline_inputs(train_path, test_path, scenario_path, inputs, error)) return false;
  *pairs = all_pairs(inputs->train);
  if (pairs->n < 2) {
    *error = train_path + ": " + model + " needs at least 2 consecutive pairs (x_t, x_t+1)";
    return false;
  }
  return true;
}

void finish_baseline_report(std::chrono::steady_clock::time_point start, double load_seconds,
                            double train_seconds, double train_cpu_seconds, BaselineInputs* inputs,
                            BaselineResult* result, TrialSet* test) {
  PredictionReport& r = result->report;
  r.timings["load"] = load_seconds;
  r.timings["train"] = train_seconds;
  if (train_cpu_seconds >= 0) r.timings["train_cpu"] = train_cpu_seconds;
  r.timings["total"] = seconds_since(start);
  *test = std::move(inputs->test);
}

bool check_prediction_options(const BaselinePredictionOptions& options, std::string* error) {
  if (options.particles < 2 || options.seeds < 1) {
    *error = "--particles must be >= 2 and --seeds >= 1";
    return false;
  }
  if (options.particles < std::max(options.mixture.kmax, 2)) {
    *error = "--particles must be at least the DPGMM's kmax (" + std::to_string(options.mixture.kmax) + ")";
    return false;
  }
  return true;
}

bool predict_and_score(const OneStepModel& model, const BaselineInputs& inputs,
                       const std::string& method, const std::string& train_path,
                       const std::string& test_path, const std::string& scenario_path,
                       const BaselinePredictionOptions& options, BaselineResult* result,
                       std::string* error) {
  if (!check_prediction_options(options, error)) return false;
  const Scenario& scenario = inputs.scenario;
  PredictionReport& r = result->report;
  r.method = method;
  r.model_path = train_path;
  r.model_checksum = inputs.train_checksum;
  r.test_path = test_path;
  r.scenario_path = scenario_path;
  r.n_trials = static_cast<int>(inputs.test.trials.size());
  r.horizon = scenario.horizon;
  r.n_x = scenario.n_x;
  r.dt = scenario.dt;
  r.runs.clear();
  double predict_total = 0, score_total = 0, predict_cpu = 0;
  int fallbacks = 0, dpgmm_repairs = 0, floored_components = 0, components = 0;
  std::vector<PredictionScores> unfloored_scores;
  nlohmann::json fallback_reasons = nlohmann::json::array();
  for (int i = 0; i < options.seeds; ++i) {
    PredictionRun run;
    run.seed = options.seed + static_cast<std::uint64_t>(i);
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = process_cpu_seconds();
    Eigen::MatrixXd variance_median;
    std::vector<Eigen::MatrixXd> particles =
        propagate_particles(model, scenario, options.particles, run.seed, &variance_median);
    std::vector<GaussianMixture> unfloored;
    Eigen::MatrixXd cloud(options.particles, scenario.n_x);
    for (int t = 0; t <= scenario.horizon; ++t) {
      for (int p = 0; p < options.particles; ++p) cloud.row(p) = particles[p].row(t);
      if (!cloud.allFinite()) {
        *error = "seed " + std::to_string(run.seed) + ": particles diverged (non-finite) at step " +
                 std::to_string(t);
        return false;
      }
      ParticleMixtureOptions mix_options = options.mixture;
      mix_options.seed = mix_seed(run.seed, std::uint64_t(t));
      GaussianMixture mixture;
      ParticleMixtureReport mix_report;
      if (!fit_particle_mixture(cloud, mix_options, &mixture, &mix_report, error)) {
        *error = "step " + std::to_string(t) + ": " + *error;
        return false;
      }
      dpgmm_repairs += mix_report.covariance_repairs;
      if (mix_report.single_gaussian_fallback) {
        ++fallbacks;
        if (fallback_reasons.size() < 5)
          fallback_reasons.push_back("seed " + std::to_string(run.seed) + " step " + std::to_string(t) +
                                     ": " + mix_report.fallback_reason);
      }
      if (options.covariance_floor && t > 0) {
        unfloored.push_back(mixture);
        floored_components += floor_covariances(variance_median.col(t), &mixture);
        components += mixture.size();
      }
      run.steps.push_back(std::move(mixture));
    }
    run.predict_seconds = seconds_since(t0);
    predict_total += run.predict_seconds;
    predict_cpu += process_cpu_seconds() - cpu0;
    const auto t1 = std::chrono::steady_clock::now();
    if (!score_prediction(run.steps, inputs.test, &run.scores, error)) return false;
    if (!score_calibration(run.steps, inputs.test, &run.calibration, error)) return false;
    if (options.covariance_floor) {
      unfloored.insert(unfloored.begin(), run.steps[0]);
      PredictionScores without;
      if (!score_prediction(unfloored, inputs.test, &without, error)) return false;
      unfloored_scores.push_back(std::move(without));
    }
    score_total += seconds_since(t1);
    if (i == 0) result->particles = std::move(particles);
    r.runs.push_back(std::move(run));
  }
  r.details["particles"] = options.particles;
  r.details["dpgmm"] = {{"kmax", options.mixture.kmax},
                        {"alpha", options.mixture.alpha},
                        {"reg_covar", options.mixture.reg_covar},
                        {"density", "plug-in mixture of the final responsibilities"},
                        {"single_gaussian_fallbacks", fallbacks},
                        {"fallback_examples", fallback_reasons},
                        {"covariance_repairs", dpgmm_repairs}};
  if (options.covariance_floor) {
    PredictionReport without;  // pools the unfloored scores as the report pools the floored
    for (PredictionScores& s : unfloored_scores) {
      PredictionRun run;
      run.scores = std::move(s);
      without.runs.push_back(std::move(run));
    }
    const PredictionScores pooled = without.pooled();
    r.details["dpgmm"]["covariance_floor"] = {
        {"rule", "each component raised to >= diag(f) (Loewner order), f_d = median over particles of "
                 "the one-step predictive variance of dim d the step's particles were sampled with"},
        {"components_floored", floored_components},
        {"components", components},
        {"nll_mean_without_floor", pooled.nll_mean()},
        {"nll_median_without_floor", pooled.nll_median()},
        {"nll_diag_mean_without_floor", pooled.nll_diag_mean()}};
  } else {
    r.details["dpgmm"]["covariance_floor"] = nullptr;
  }
  r.timings["predict"] = predict_total;
  r.timings["predict_cpu"] = predict_cpu;
  r.timings["score"] = score_total;
  return true;
}

}  // namespace hgp
