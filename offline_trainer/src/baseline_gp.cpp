// baseline_gp.cpp - one GP on all pairs, 50 sampled particles, a DPGMM per step.
#include "baseline_gp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "elapsed_time.hpp"
#include "gp_export.hpp"

namespace hgp {
void predict_gp_spec(const GpSpec& gp, const Eigen::VectorXd& xu, Eigen::VectorXd* mean,
                     Eigen::VectorXd* variance) {
  const int n_in = gp.n_in, m = gp.n_inducing;
  mean->resize(gp.n_out);
  variance->resize(gp.n_out);
  for (int d = 0; d < gp.n_out; ++d) {
    const Eigen::Map<const Eigen::VectorXd> lengthscale(gp.lengthscale.data() + size_t(d) * n_in, n_in);
    const Eigen::Map<const Eigen::MatrixXd> z(gp.inducing.data() + size_t(d) * n_in * m, n_in, m);
    const Eigen::Map<const Eigen::VectorXd> weights(gp.weights.data() + size_t(d) * m, m);
    const Eigen::Map<const Eigen::MatrixXd> l_uu(gp.chol_kuu.data() + size_t(d) * m * m, m, m);
    const Eigen::Map<const Eigen::MatrixXd> l_b(gp.chol_b.data() + size_t(d) * m * m, m, m);
    const Eigen::ArrayXd inv_l = lengthscale.array().inverse();
    Eigen::VectorXd k(m);
    for (int j = 0; j < m; ++j)
      k[j] = gp.signal_var[d] * std::exp(-0.5 * ((z.col(j) - xu).array() * inv_l).square().sum());
    (*mean)[d] = gp.output_mean[d] + k.dot(weights);
    const Eigen::VectorXd v = l_uu.triangularView<Eigen::Lower>().solve(k);
    const Eigen::VectorXd w = l_b.triangularView<Eigen::Lower>().solve(v);
    const double latent = gp.signal_var[d] - v.squaredNorm() + w.squaredNorm();
    (*variance)[d] = std::max(latent, 0.0) + gp.noise_var[d];
  }
}

OneStepModel gp_one_step_model(const GpSpec& gp) {
  return [&gp](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean, Eigen::MatrixXd* variance) {
    mean->resize(gp.n_out, xu.cols());
    variance->resize(gp.n_out, xu.cols());
    Eigen::VectorXd m, v;
    for (Eigen::Index p = 0; p < xu.cols(); ++p) {
      predict_gp_spec(gp, xu.col(p), &m, &v);
      mean->col(p) = m;
      variance->col(p) = v;
    }
  };
}

std::vector<Eigen::MatrixXd> propagate_particles(const GpSpec& gp, const Scenario& scenario,
                                                 int n_particles, std::uint64_t seed) {
  return propagate_particles(gp_one_step_model(gp), scenario, n_particles, seed);
}

bool run_gp_baseline(const GpBaselineOptions& options, GpBaselineResult* result, TrialSet* test,
                     std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  BaselinePredictionOptions prediction;
  prediction.particles = options.particles;
  prediction.seed = options.seed;
  prediction.seeds = options.seeds;
  prediction.mixture = options.mixture;
  prediction.covariance_floor = options.covariance_floor;
  if (options.inducing < 0) {
    *error = "--inducing must be >= 0";
    return false;
  }
  if (!check_prediction_options(prediction, error)) return false;
  BaselineInputs inputs;
  if (!load_baseline_inputs(options.train_path, options.test_path, options.scenario_path, &inputs, error))
    return false;
  const double load_seconds = seconds_since(start);

  // 1. One GP on all pairs.
  const auto train_start = std::chrono::steady_clock::now();
  const PairData pairs = all_pairs(inputs.train);
  const GpDataset dataset = pairs.dataset("gp baseline");
  GpTrainOptions gp_options;
  gp_options.max_inducing = options.inducing;
  gp_options.max_iterations = options.gp_iterations;
  gp_options.seed = options.seed;
  gp_options.threads = std::max(1, options.threads);
  const TrainedGp trained = train_gp(dataset, gp_options);
  if (!trained.ok()) {
    std::string why;
    for (const TrainedGpOutput& o : trained.outputs)
      if (!o.ok) why = o.message;
    *error = "GP baseline training failed: " + why;
    return false;
  }
  GpSpec spec;
  if (!export_gp_spec(dataset, trained, &spec, error, gp_options.exact_export_jitter)) return false;
  const double train_seconds = seconds_since(train_start);

  // 2, 3. Particles, a DPGMM per step, scores.
  if (!predict_and_score(gp_one_step_model(spec), inputs, "gp-baseline", options.train_path,
                         options.test_path, options.scenario_path, prediction, result, error))
    return false;
  nlohmann::json outputs = nlohmann::json::array();
  for (int d = 0; d < trained.n_out; ++d) {
    const TrainedGpOutput& o = trained.outputs[d];
    outputs.push_back({{"output", d},
                       {"lengthscale", o.hyper.lengthscale},
                       {"signal_var", o.hyper.signal_var},
                       {"noise_var", o.hyper.noise_var},
                       {"nlml", o.nlml}});
  }
  PredictionReport& r = result->report;
  r.details["gp"] = {{"training_pairs", trained.n},
                     {"kind", trained.sparse ? "sparse VFE" : "exact"},
                     {"inducing", trained.n_inducing},
                     {"outputs", outputs}};
  finish_baseline_report(start, load_seconds, train_seconds, -1, &inputs, result, test);
  return true;
}

}  // namespace hgp
