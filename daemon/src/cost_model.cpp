#include "cost_model.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "hgp/clock.hpp"

namespace hgpd {
namespace {

// A request like the ones the model serves: p(x0) and a constant action at the most likely
// initial mode's operating point (where its dynamics GP has data), spread over a tenth of
// that data's standard deviation. A request far from the data (the origin, say) sends the
// guard samples to several modes at once, so every step propagates several splits, and the
// calibration would price a sample 5-10x what it costs in real requests.
struct CalibrationRequest {
  CalibrationRequest(const hgp_model* model, int n_x, int n_u, int n_modes)
      : mean(size_t(n_x), 0.0), cov(size_t(n_x * n_x), 0.0), K(size_t(n_u * n_x), 0.0),
        k(size_t(n_u), 0.0), S(size_t(n_u * n_u), 0.0) {
    int mode = 0;
    double best = -1;
    for (int i = 0; i < n_modes; ++i) {
      double prob = 0;
      if (hgp_model_initial_probability(model, i, &prob) == HGP_OK && prob > best) {
        best = prob;
        mode = i;
      }
    }
    std::vector<double> xu_mean(size_t(n_x + n_u), 0.0), xu_var(size_t(n_x + n_u), 1.0);
    hgp_model_operating_point(model, mode, xu_mean.data(), xu_var.data());
    const auto spread = [](double var) { return std::max(1e-8, 0.01 * var); };
    for (int i = 0; i < n_x; ++i) {
      mean[size_t(i)] = xu_mean[size_t(i)];
      cov[size_t(i * n_x + i)] = spread(xu_var[size_t(i)]);
    }
    for (int i = 0; i < n_u; ++i) {
      k[size_t(i)] = xu_mean[size_t(n_x + i)];
      S[size_t(i * n_u + i)] = spread(xu_var[size_t(n_x + i)]);
    }
    hgp_rollout_request_init(&request);
    request.x0_mean = mean.data();
    request.x0_cov = cov.data();
    request.initial_mode = mode;
    request.policy.n_steps = 1;
    request.policy.K = K.data();
    request.policy.k = k.data();
    request.policy.S = S.data();
    request.max_segments = 1;
    request.seed = 12345;
  }
  std::vector<double> mean, cov, K, k, S;
  hgp_rollout_request request;
};

}  // namespace

bool calibrate_cost_model(const hgp_model* model, hgp_workspace* workspace,
                          hgp_rollout_result* result, int max_horizon, int mc_samples,
                          const std::atomic<bool>* cancel, double budget_s, CostModel* cost,
                          std::string* error) {
  hgp_model_info info;
  hgp_model_get_info(model, &info);
  CalibrationRequest calibration(model, info.n_x, info.n_u, info.n_modes);
  const auto start = std::chrono::steady_clock::now();
  calibration.request.deadline_ns = hgp::monotonic_ns() + int64_t(budget_s * 1e9);
  int runs = 0;
  // The fastest of 5: a stall or a preemption only ever adds time, and the load while
  // serving is learned on top (CostTracker); BENCHMARKS.md section 12 has the spread the
  // median of 3 gave on a stalling host.
  auto time_rollout = [&](int horizon, int samples, double* seconds,
                          int32_t propagation = HGP_PROPAGATE_UNSCENTED) {
    double times[5];
    for (double& t : times) {
      if (cancel && cancel->load()) {
        *error = "cost calibration interrupted";
        return false;
      }
      calibration.request.horizon = horizon;
      calibration.request.mc_samples = samples;
      calibration.request.variance_at_centre = propagation;
      const auto t0 = std::chrono::steady_clock::now();
      const hgp_status status = hgp_rollout(model, workspace, &calibration.request, result, nullptr);
      t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++runs;
      if (status == HGP_ERR_DEADLINE) {
        char line[256];
        std::snprintf(line, sizeof(line),
                      "cost calibration gave up after %.0f s (%d timed rollouts done): the model "
                      "is too slow to serve at --max-horizon %d, --mc-samples %d",
                      budget_s, runs - 1, max_horizon, mc_samples);
        *error = line;
        return false;
      }
      if (status != HGP_OK) {
        *error = std::string("cost calibration rollout failed: ") + hgp_status_message(status);
        return false;
      }
    }
    *seconds = *std::min_element(times, times + 5);
    return true;
  };
  const int long_horizon = std::min(max_horizon, 25);
  const int few = std::max(1, mc_samples / 4), many = mc_samples;
  double t_long_many = 0, t_long_few = 0, t_short_many = 0, t_long_few_centre = 0, t_long_few_linearised = 0;
  if (!time_rollout(1, many, &t_short_many) ||  // warm-up: caches, page faults
      !time_rollout(long_horizon, many, &t_long_many) ||
      !time_rollout(long_horizon, few, &t_long_few) || !time_rollout(1, many, &t_short_many) ||
      !time_rollout(long_horizon, few, &t_long_few_centre, HGP_PROPAGATE_CENTRE_VARIANCE) ||
      !time_rollout(long_horizon, few, &t_long_few_linearised, HGP_PROPAGATE_LINEARISED))
    return false;

  const double per_step_many = long_horizon > 1
                                   ? (t_long_many - t_short_many) / (long_horizon - 1)
                                   : t_long_many;
  cost->per_sample_s =
      many > few ? std::max(0.0, (t_long_many - t_long_few) / long_horizon / (many - few)) : 0.0;
  cost->per_step_s = std::max(1e-9, per_step_many - cost->per_sample_s * many);
  cost->fixed_s = std::max(0.0, t_short_many - per_step_many);
  // The centre-point variance and the linearised propagation change the GP part only: the
  // same sample cost, the UT's step less what they save.
  const auto cheaper_step_s = [&](double t_long_few_cheaper) {
    const double delta = (t_long_few - t_long_few_cheaper) / long_horizon;
    return std::max(1e-9, std::min(cost->per_step_s, cost->per_step_s - delta));
  };
  cost->per_step_centre_s = cheaper_step_s(t_long_few_centre);
  cost->per_step_linearised_s = cheaper_step_s(t_long_few_linearised);
  cost->calibration_rollouts = runs;
  cost->calibration_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

std::string describe_cost_model(const CostModel& c) {
  char line[256];
  std::snprintf(line, sizeof(line),
                "cost model: %.1f us + %.2f us/step/component (%.2f with the centre-point "
                "variance, %.2f linearised) + %.4f us/sample/step/component (%d timed rollouts, %.1f ms)",
                c.fixed_s * 1e6, c.per_step_s * 1e6, c.per_step_centre_s * 1e6, c.per_step_linearised_s * 1e6,
                c.per_sample_s * 1e6,
                c.calibration_rollouts, c.calibration_seconds * 1e3);
  return line;
}

}  // namespace hgpd
