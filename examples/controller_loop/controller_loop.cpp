// controller_loop.cpp - hgp inside a fixed-rate control loop: every period the controller
// asks for a rollout from its current state estimate with a deadline inside the period, uses
// the prediction, and sleeps until the next period. Everything is allocated before the loop.
// At the end it reports the rollout latencies against the period.
// usage: controller_loop MODEL.hgp [--rate HZ] [--cycles N] [--horizon H] [--budget-ms MS]
#include <hgp/clock.hpp>
#include <hgp/hgp.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct Options {
  std::string model_path;
  double rate_hz = 20;
  int cycles = 100;
  int horizon = 50;
  double budget_ms = 0;  // 0 = 80 % of the period
};

bool parse(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") return false;
    if (flag.rfind("--", 0) != 0) {
      if (!o->model_path.empty()) return false;
      o->model_path = flag;
      continue;
    }
    if (i + 1 >= argc) return false;
    char* end = nullptr;
    const double value = std::strtod(argv[++i], &end);
    if (end == argv[i] || *end != '\0') return false;
    if (flag == "--rate" && value > 0 && value <= 10000) o->rate_hz = value;
    else if (flag == "--cycles" && value >= 1 && value <= 1e7) o->cycles = int(value);
    else if (flag == "--horizon" && value >= 1 && value <= 10000) o->horizon = int(value);
    else if (flag == "--budget-ms" && value > 0) o->budget_ms = value;
    else return false;
  }
  return !o->model_path.empty();
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, &options)) {
    std::fprintf(stderr, "usage: controller_loop MODEL.hgp [--rate HZ] [--cycles N] [--horizon H] [--budget-ms MS]\n");
    return 2;
  }
  hgp_model* model = nullptr;
  char error[256];
  if (hgp_model_load_file(options.model_path.c_str(), &model, error, sizeof error) != HGP_OK) {
    std::fprintf(stderr, "controller_loop: %s\n", error);
    return 1;
  }
  hgp_model_info info;
  hgp_model_get_info(model, &info);
  const int n_x = info.n_x, n_u = info.n_u;

  const hgp_limits limits = {options.horizon, 8, 100};
  hgp_workspace* workspace = nullptr;
  if (hgp_status s = hgp_workspace_new(model, &limits, &workspace); s != HGP_OK) {
    std::fprintf(stderr, "controller_loop: workspace: %s\n", hgp_status_message(s));
    return 1;
  }
  std::vector<unsigned char> result_memory(hgp_result_size(n_x, options.horizon, limits.max_segments));
  hgp_rollout_result result;
  hgp_result_bind(&result, n_x, options.horizon, limits.max_segments, result_memory.data(), result_memory.size());

  std::vector<double> x(size_t(n_x), 0.0), cov(size_t(n_x * n_x), 0.0);
  std::vector<double> K(size_t(n_u * n_x), 0.0), k(size_t(n_u), 0.3), S(size_t(n_u * n_u), 0.0);
  for (int i = 0; i < n_x; ++i) cov[size_t(i * n_x + i)] = 1e-4;
  for (int i = 0; i < n_u; ++i) S[size_t(i * n_u + i)] = 1e-4;
  hgp_rollout_request request;
  hgp_rollout_request_init(&request);
  request.horizon = options.horizon;
  request.x0_mean = x.data();
  request.x0_cov = cov.data();
  request.initial_mode = -1;
  request.policy.n_steps = 1;
  request.policy.K = K.data();
  request.policy.k = k.data();
  request.policy.S = S.data();

  const int64_t period_ns = int64_t(1e9 / options.rate_hz);
  const int64_t budget_ns = options.budget_ms > 0 ? int64_t(options.budget_ms * 1e6) : period_ns * 8 / 10;
  std::vector<double> latency_ms;
  latency_ms.reserve(size_t(options.cycles));
  int truncated = 0, overruns = 0, failures = 0;
  int64_t next_cycle = hgp::monotonic_ns();
  for (int cycle = 0; cycle < options.cycles; ++cycle) {
    const int64_t start = hgp::monotonic_ns();
    request.deadline_ns = start + budget_ns;
    request.seed = uint64_t(cycle);
    hgp_rollout_stats stats;
    const hgp_status status = hgp_rollout(model, workspace, &request, &result, &stats);
    const int64_t end = hgp::monotonic_ns();
    latency_ms.push_back(1e-6 * double(end - start));
    if (status == HGP_ERR_DEADLINE) ++truncated;
    else if (status != HGP_OK) ++failures;
    // The controller's next estimate: the predicted mean one step ahead (a stand-in for the
    // robot's measured state), restarted at 0 when the prediction runs away.
    if (result.steps_written > 1) {
      for (int i = 0; i < n_x; ++i) {
        double mean = 0;
        for (int c = 0; c < result.n_components[1]; ++c) {
          const int slot = result.capacity_segments + c;
          mean += result.weight[slot] * result.mean[size_t(slot) * size_t(n_x) + size_t(i)];
        }
        x[size_t(i)] = std::abs(mean) < 1e3 ? mean : 0.0;
      }
    }
    next_cycle += period_ns;
    if (end > next_cycle) {
      ++overruns;
      next_cycle = end;  // skip, do not try to catch up
    }
    const timespec wake = {time_t(next_cycle / 1000000000), long(next_cycle % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) != 0) {
    }
  }
  std::printf("%d cycles at %.1f Hz (period %.2f ms, rollout budget %.2f ms), horizon %d\n", options.cycles,
              options.rate_hz, 1e-6 * double(period_ns), 1e-6 * double(budget_ns), options.horizon);
  std::printf("rollout latency ms: median %.3f  p99 %.3f  max %.3f\n", percentile(latency_ms, 0.5),
              percentile(latency_ms, 0.99), percentile(latency_ms, 1.0));
  std::printf("deadline-truncated %d, overran the period %d, failed %d\n", truncated, overruns, failures);
  hgp_workspace_free(workspace);
  hgp_model_free(model);
  return failures == 0 ? 0 : 1;
}
