// hgp-bench - latency of the runtime's hot paths, on synthetic models or a model file.
//   hgp-bench rollout [--rollouts N] [--horizon T] [--samples N] [--segments S] [--seed S]
//   hgp-bench guard   [--points N] [--model M] [--linearised [--gamma G]]
//   hgp-bench gp      [--repeats N] [--model M]
//   hgp-bench samples [--repeats N]
//   hgp-bench reduction [--components B] [--arrivals K] [--modes M] [--n-x N] [--repeats N]
// Single thread, pinned to one core. Prints hgp_build_info() first so every figure
// says which build produced it. FLOP counts are analytic (gp_predict_flops,
// svm_flops_per_point): a multiply-add counts 2, an exp 1.
#include <libsvm/svm.h>
#include <sched.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_timing.hpp"
#include "elapsed_time.hpp"
#include "gp_builder.hpp"
#include "gp_predict.hpp"
#include "gp_reference.hpp"
#include "guard_linear.hpp"
#include "hgp/clock.hpp"
#include "hgp/hgp.h"
#include "libsvm_convert.hpp"
#include "model_internal.hpp"
#include "scenario.hpp"
#include "svm_guard.hpp"
#include "synthetic_model.hpp"
#include "test_support.hpp"
#include "thread_placement.hpp"
#include "workspace.hpp"

namespace hgp_bench {
int bench_daemon(int argc, char** argv);  // bench_daemon.cpp
int bench_batch(int argc, char** argv);   // bench_batch.cpp
int bench_samples(int argc, char** argv);  // bench_samples.cpp
int bench_reduction(int argc, char** argv);  // bench_reduction.cpp
}

namespace {

using hgp::seconds_since;
using hgp_bench::percentile;
using hgp::thread_cpu_seconds;
using Clock = std::chrono::steady_clock;

void usage(FILE* out) {
  std::fprintf(out,
               "usage: hgp-bench rollout|guard|gp|samples|reduction|daemon|batch [options]\n"
               "  rollout  synthetic arm-size model (n_x 14, n_u 7, 8 modes, 12 transitions,\n"
               "           64 inducing points, 400 support vectors): per-rollout latency\n"
               "           --rollouts N (200) --horizon T (100) --samples N (210)\n"
               "           --segments S (4) --seed S (1) --centre-variance (authors' GP variance)\n"
               "           --linearised (first-order propagation at each component's mean)\n"
               "           --components B: component budget (several per mode; sets --segments to B\n"
               "           when that is smaller; default 0, one Gaussian per mode)\n"
               "           --model M --scenario S.json: a model file and its scenario instead\n"
               "  guard    flat guard vs libsvm svm_predict on the same points: labels, speed\n"
               "           --points N (20000)\n"
               "           --model M: the guard of a model file, at points near its support vectors\n"
               "           --linearised: also the guard linearised per sample cloud (guard_linear.hpp)\n"
               "           --gamma G: the synthetic guard's RBF gamma (1/21)\n"
               "  gp       batched sparse GP vs a dense exact evaluation\n"
               "           --repeats N (2000)\n"
               "           --model M: every GP of a model file vs the direct evaluation of its equations\n"
               "  samples  standard normals and policy samples of a segment step, arm size\n"
               "           --repeats N (3000)\n"
               "  reduction  the component budget's reduction alone (Runnalls' rule) per step, n_x 14:\n"
               "           --components B (8) --arrivals K (16) --modes M (4) --n-x N (14) --repeats N (20000)\n"
               "  daemon   hgpd end to end over LCM (hgp-bench daemon --help)\n"
               "  batch    a batch of candidates with a cost reply vs single requests (hgp-bench batch --help)\n"
               "  --help   this text\n");
}

bool parse_int(int argc, char** argv, int* i, const char* name, int* value, int low = 1) {
  if (std::strcmp(argv[*i], name) != 0) return false;
  if (*i + 1 >= argc) {
    std::fprintf(stderr, "hgp-bench: %s needs a value\n", name);
    std::exit(2);
  }
  char* end = nullptr;
  const long v = std::strtol(argv[*i + 1], &end, 10);
  if (!end || *end || v < low || v > 100000000) {
    std::fprintf(stderr, "hgp-bench: %s wants an integer of at least %d, got '%s'\n", name, low, argv[*i + 1]);
    std::exit(2);
  }
  *value = int(v);
  *i += 1;
  return true;
}

bool parse_path(int argc, char** argv, int* i, const char* name, std::string* value) {
  if (std::strcmp(argv[*i], name) != 0) return false;
  if (*i + 1 >= argc || !argv[*i + 1][0]) {
    std::fprintf(stderr, "hgp-bench: %s needs a file name\n", name);
    std::exit(2);
  }
  *value = argv[++*i];
  return true;
}

// The core this thread is on now (best effort: an unpinned run still measures).
void pin_to_one_core() {
  const int cpu = sched_getcpu();
  std::string ignored;
  hgpd::pin_thread(pthread_self(), cpu >= 0 ? cpu : 0, &ignored);
}

// Eigen GEMM rate (same compiler flags as the runtime) on square matrices of size n,
// per second of this thread's CPU time (the same clock as the rollouts' GFLOP/s, so a
// loaded machine does not flatter the ratio).
double eigen_gemm_gflops(int n) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n), b = Eigen::MatrixXd::Random(n, n), c(n, n);
  c.noalias() = a * b;
  int reps = 0;
  const double start = thread_cpu_seconds();
  do {
    c.noalias() = a * b;
    ++reps;
  } while (thread_cpu_seconds() - start < 0.5);
  const double t = thread_cpu_seconds() - start;
  if (c(0, 0) == 12345.678) std::printf(" ");  // keep the product alive
  return 2.0 * n * n * double(n) * reps / t * 1e-9;
}

int bench_rollout(int argc, char** argv) {
  int rollouts = 200, horizon = 100, samples = 210, segments = 4, seed = 1, budget = 0;
  int propagation = HGP_PROPAGATE_UNSCENTED;
  bool horizon_given = false;
  std::string model_path, scenario_path;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--centre-variance") || !std::strcmp(argv[i], "--linearised")) {
      propagation = argv[i][2] == 'c' ? HGP_PROPAGATE_CENTRE_VARIANCE : HGP_PROPAGATE_LINEARISED;
      continue;
    }
    if (parse_path(argc, argv, &i, "--model", &model_path)) continue;
    if (parse_path(argc, argv, &i, "--scenario", &scenario_path)) continue;
    if (!std::strcmp(argv[i], "--horizon")) horizon_given = true;
    if (parse_int(argc, argv, &i, "--rollouts", &rollouts) || parse_int(argc, argv, &i, "--horizon", &horizon) ||
        parse_int(argc, argv, &i, "--samples", &samples) || parse_int(argc, argv, &i, "--segments", &segments) ||
        parse_int(argc, argv, &i, "--seed", &seed) || parse_int(argc, argv, &i, "--components", &budget, 0))
      continue;
    std::fprintf(stderr, "hgp-bench rollout: unknown option '%s'\n", argv[i]);
    return 2;
  }
  if (model_path.empty() != scenario_path.empty()) {
    std::fprintf(stderr, "hgp-bench rollout: --model and --scenario go together\n");
    return 2;
  }
  segments = std::max(segments, budget);
  const hgp_test::SyntheticSizes sizes;  // the arm's size
  const auto build_start = Clock::now();
  hgp_model* file_model = nullptr;
  hgp::Scenario scenario;
  std::unique_ptr<hgp_test::LoadedModel> loaded;
  const hgp_model* model = nullptr;
  if (!model_path.empty()) {
    char error[256] = "";
    std::string scenario_error;
    if (hgp_model_load_file(model_path.c_str(), &file_model, error, sizeof(error)) != HGP_OK) {
      std::fprintf(stderr, "hgp-bench rollout: %s\n", error);
      return 1;
    }
    if (!hgp::read_scenario(scenario_path, &scenario, &scenario_error)) {
      std::fprintf(stderr, "hgp-bench rollout: %s\n", scenario_error.c_str());
      return 1;
    }
    if (!horizon_given) horizon = scenario.horizon;
    model = file_model;
    hgp_model_info info{};
    hgp_model_get_info(model, &info);
    std::printf("model: %s (n_x %d, n_u %d, %d modes, %d transitions), scenario %s\n", model_path.c_str(),
                info.n_x, info.n_u, info.n_modes, info.n_transitions, scenario_path.c_str());
  } else {
    loaded.reset(new hgp_test::LoadedModel(hgp_test::synthetic_model(sizes, 2020)));
    if (loaded->status != HGP_OK) {
      std::fprintf(stderr, "hgp-bench: synthetic model did not load: %s\n", loaded->error.c_str());
      return 1;
    }
    model = loaded->model;
    std::printf("model: n_x %d, n_u %d, %d modes, %d transitions, %d inducing/GP, %d SVs (built in %.2f s)\n",
                sizes.n_x, sizes.n_u, sizes.n_modes, sizes.n_transitions, sizes.n_inducing, sizes.n_sv,
                seconds_since(build_start));
  }
  hgp_test::RolloutRunner r(model, hgp_limits{horizon, segments, samples});
  if (r.create_status != HGP_OK) {
    std::fprintf(stderr, "hgp-bench: workspace: %s\n", hgp_status_message(r.create_status));
    return 1;
  }
  const int n_x = r.n_x, n_u = r.n_u;
  if (file_model) {
    r.x0_mean = scenario.x0_mean;
    r.x0_cov = scenario.x0_cov;
    r.K = scenario.K;
    r.k = scenario.k;
    r.S = scenario.S;
    r.request.policy.u_min = scenario.u_min.empty() ? nullptr : scenario.u_min.data();
    r.request.policy.u_max = scenario.u_max.empty() ? nullptr : scenario.u_max.data();
    r.request.initial_mode = -1;  // the model's prior, as hgpd's default
  } else {
    for (int i = 0; i < n_x; ++i) r.x0_cov[size_t(i) * n_x + i] = 1e-3;
    for (int i = 0; i < n_u; ++i) {
      r.K[size_t(i) * n_x + i] = -0.2;
      r.K[size_t(i) * n_x + n_u + i] = -0.05;
      r.S[size_t(i) * n_u + i] = 1e-4;
    }
    r.request.initial_mode = 0;
  }
  r.request.variance_at_centre = propagation;
  r.request.component_budget = budget;
  std::printf("rollout: T %d, %d MC samples, at most %d segments (%s), %d rollouts, one core, GP variance %s\n",
              horizon, samples, segments, budget > 0 ? "component budget" : "one per mode", rollouts,
              propagation == HGP_PROPAGATE_CENTRE_VARIANCE ? "at the centre point (--centre-variance)"
              : propagation == HGP_PROPAGATE_LINEARISED   ? "and mean linearised at the centre (--linearised)"
                                                          : "expected over sigma points (default)");
  for (int w = 0; w < 3; ++w) r.run();  // warm-up
  std::vector<double> latency, cpu;
  double flops = 0, segment_steps = 0, segments_max = 0, guard_samples = 0, guard_exact = 0, pruned = 0;
  for (int i = 0; i < rollouts; ++i) {
    r.request.seed = uint64_t(seed) * 1000003 + i;
    const auto start = Clock::now();
    const double cpu_start = thread_cpu_seconds();
    const hgp_status status = r.run();
    cpu.push_back(thread_cpu_seconds() - cpu_start);
    latency.push_back(seconds_since(start));
    if (status != HGP_OK) {
      std::fprintf(stderr, "hgp-bench: rollout failed: %s\n", hgp_status_message(status));
      return 1;
    }
    flops += r.workspace->last_flops;
    for (int t = 0; t < horizon; ++t) segment_steps += r.result.n_components[t];
    segments_max = std::max(segments_max, double(r.stats.segments_max));
    guard_samples += double(r.stats.guard_samples);
    guard_exact += double(r.stats.guard_exact_samples);
    pruned += r.stats.mass_pruned;
  }
  double total_time = 0;
  for (double t : latency) total_time += t;
  const double median = percentile(latency, 0.5), p99 = percentile(latency, 0.99);
  std::printf("latency per rollout: median %.3f ms, p99 %.3f ms, min %.3f ms, max %.3f ms\n", median * 1e3,
              p99 * 1e3, percentile(latency, 0.0001) * 1e3, percentile(latency, 1.0) * 1e3);
  std::printf("thread CPU per rollout: median %.3f ms, p99 %.3f ms (wall minus time the core was taken by others)\n",
              percentile(cpu, 0.5) * 1e3, percentile(cpu, 0.99) * 1e3);
  double total_cpu = 0;
  for (double t : cpu) total_cpu += t;
  std::printf("achieved per CPU second: %.2f GFLOP/s\n", flops / total_cpu * 1e-9);
  std::printf("segments: %.2f per step on average, max %d; workspace %zu bytes, scratch high water %zu bytes\n",
              segment_steps / (double(rollouts) * horizon), int(segments_max), r.stats.workspace_bytes,
              r.stats.workspace_high_water);
  std::printf("guard: %.0f samples per rollout, %.1f %% certified by the linearised guard, the rest by its "
              "fast or exact path; kernels %s\n",
              guard_samples / rollouts, guard_samples > 0 ? 100 * (1 - guard_exact / guard_samples) : 0.0,
              hgp::active_kernels().path);
  std::printf("pruned: %.3g of the mixture's mass per rollout (prune_weight %g and the component cap)\n",
              pruned / rollouts, HGP_DEFAULT_PRUNE_WEIGHT);
  std::printf("work: %.1f MFLOP per rollout (analytic: guard + GP kernels), achieved %.2f GFLOP/s\n",
              flops / rollouts * 1e-6, flops / total_time * 1e-9);
  const double gemm = eigen_gemm_gflops(256);
  std::printf("Eigen GEMM (256x256, same flags, per CPU second): %.2f GFLOP/s; rollout/GEMM %.0f%% (target >= 30%%)\n",
              gemm, 100 * flops / total_cpu * 1e-9 / gemm);
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 0) load[0] = -1;
  std::printf("load average (1 min) at the end: %.2f\n", load[0]);
  std::printf("target median <= 5 ms: %s (thread-CPU median %s)\n", median <= 5e-3 ? "met" : "NOT met",
              percentile(cpu, 0.5) <= 5e-3 ? "met" : "NOT met");
  if (file_model) hgp_model_free(file_model);
  return 0;
}

void silent(const char*) {}

// The flat guard against libsvm's svm_predict on the same points x (raw inputs,
// n_in x points): labels and speed, exact and fast batches and one point per
// hgp_guard_predict call on model (which holds this guard). Returns the exit status.
int compare_guard(const hgp::SvmView& view, const svm_model* libsvm, const hgp_model* model,
                  const std::vector<double>& x, int points) {
  const int d = view.n_in;
  std::vector<std::vector<svm_node>> queries(points, std::vector<svm_node>(d + 1));
  for (int p = 0; p < points; ++p) {
    for (int i = 0; i < d; ++i)
      queries[p][i] = svm_node{i + 1, (x[size_t(p) * d + i] - view.input_mean[i]) / view.input_std[i]};
    queries[p][d].index = -1;
  }
  std::vector<int32_t> ours(points), theirs(points), exact(points);
  auto start = Clock::now();
  double cpu0 = thread_cpu_seconds();
  for (int p = 0; p < points; ++p) theirs[p] = int32_t(svm_predict(libsvm, queries[p].data()));
  const double t_libsvm = seconds_since(start), c_libsvm = thread_cpu_seconds() - cpu0;

  std::vector<double> sv_rows(size_t(view.n_sv) * d);
  hgp::transpose_support_vectors(view, sv_rows.data());
  hgp_test::AlignedBuffer memory(hgp::svm_scratch_bytes(view));
  hgp::ScratchArena scratch(memory.data, memory.size);
  // Rollout-sized batches (210 points, one segment-step's MC samples).
  const int batch = 210;
  auto run_batches = [&](bool fast, int32_t* out) {
    for (int first = 0; first < points; first += batch) {
      const int count = std::min(batch, points - first);
      if (fast)
        hgp::svm_classify_fast(view, sv_rows.data(), x.data() + size_t(first) * d, count, out + first, scratch);
      else
        hgp::svm_classify_exact(view, sv_rows.data(), x.data() + size_t(first) * d, count, out + first, nullptr,
                                scratch);
    }
  };
  start = Clock::now();
  cpu0 = thread_cpu_seconds();
  run_batches(false, exact.data());
  const double t_exact = seconds_since(start), c_exact = thread_cpu_seconds() - cpu0;
  hgp::reset_guard_fast_counts();
  start = Clock::now();
  cpu0 = thread_cpu_seconds();
  run_batches(true, ours.data());
  const double t_batch = seconds_since(start), c_batch = thread_cpu_seconds() - cpu0;
  const hgp::GuardFastCounts counts = hgp::guard_fast_counts();
  int mismatches = 0, exact_mismatches = 0;
  std::vector<int> label_count(view.n_class, 0);
  for (int p = 0; p < points; ++p) {
    mismatches += ours[p] != theirs[p];
    exact_mismatches += exact[p] != theirs[p];
    for (int c = 0; c < view.n_class; ++c) label_count[c] += theirs[p] == view.labels[c];
  }

  hgp_workspace* ws = nullptr;
  const hgp_limits limits{1, 1, 1};
  double t_single = 0;
  int single_mismatches = points;
  if (hgp_workspace_new(model, &limits, &ws) == HGP_OK) {
    single_mismatches = 0;
    start = Clock::now();
    for (int p = 0; p < points; ++p) {
      int32_t mode = -1;
      hgp_guard_predict(model, ws, x.data() + size_t(p) * d, &mode, nullptr);
      single_mismatches += mode != theirs[p];
    }
    t_single = seconds_since(start);
    hgp_workspace_free(ws);
  }
  std::printf("points per label (libsvm):");
  for (int c = 0; c < view.n_class; ++c) std::printf(" %d: %d", view.labels[c], label_count[c]);
  std::printf("\n");
  const double per_point = hgp::svm_flops_per_point(view);
  const double per_point_fast = hgp::svm_fast_flops_per_point(view);
  const bool identical = mismatches == 0 && exact_mismatches == 0 && single_mismatches == 0;
  std::printf("labels identical to svm_predict: %s (%d mismatches fast batch, %d exact batch, %d single)\n",
              identical ? "yes" : "NO", mismatches, exact_mismatches, single_mismatches);
  std::printf("rollout default path in this build: %s\n", hgp::kGuardFastDefault ? "fast + fallback" : "exact");
  std::printf("fast path: %ld points, %ld exact fallbacks (%.3f%%)\n", counts.points, counts.fallbacks,
              counts.points ? 100.0 * counts.fallbacks / counts.points : 0.0);
  std::printf("                             wall us/pt  CPU us/pt  speed vs libsvm (CPU)  GFLOP/s (CPU)\n");
  std::printf("libsvm svm_predict:          %9.2f  %9.2f  %8.2fx\n", t_libsvm / points * 1e6,
              c_libsvm / points * 1e6, 1.0);
  std::printf("hgp exact, batches of %d:   %9.2f  %9.2f  %8.2fx  %12.2f\n", batch, t_exact / points * 1e6,
              c_exact / points * 1e6, c_libsvm / c_exact, per_point * points / c_exact * 1e-9);
  std::printf("hgp fast+fallback, %d:      %9.2f  %9.2f  %8.2fx  %12.2f\n", batch, t_batch / points * 1e6,
              c_batch / points * 1e6, c_libsvm / c_batch, per_point_fast * points / c_batch * 1e-9);
  std::printf("hgp_guard_predict (1 pt):    %9.2f  %9s  %8.2fx (wall)\n", t_single / points * 1e6, "-",
              t_single > 0 ? t_libsvm / t_single : 0.0);
  std::printf("Eigen GEMM (256x256, same flags, per CPU second): %.2f GFLOP/s\n", eigen_gemm_gflops(256));
  return identical ? 0 : 1;
}

// The guard linearised per Monte Carlo cloud (guard_linear.hpp) against its fast path, on
// clouds as a rollout makes them: 210 samples from N(centre, diag(spread^2)) in standardised
// units, centres a random support vector plus N(0, 0.5^2) per input. Per spread: CPU us
// per sample of both, the share sent to the exact path, labels against svm_predict.
int compare_guard_linearised(const hgp::SvmView& view, const svm_model* libsvm, int points) {
  const int d = view.n_in, batch = 210, clouds = std::max(1, points / batch);
  std::vector<double> sv_rows(size_t(view.n_sv) * d);
  hgp::transpose_support_vectors(view, sv_rows.data());
  hgp_test::AlignedBuffer memory(hgp::guard_linear_scratch_bytes(view));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::printf("linearised guard, %d clouds of %d samples per spread (standardised units):\n", clouds, batch);
  std::printf("  spread  fast+fallback us/pt  linearised us/pt  speed-up  to exact path  whole batches  "
              "labels = svm_predict\n");
  int status = 0;
  for (double spread : {0.003, 0.01, 0.03, 0.1, 0.3}) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> normal(0, 1);
    std::uniform_int_distribution<int> pick(0, view.n_sv - 1);
    std::vector<double> centres(size_t(clouds) * d), x(size_t(clouds) * batch * d);
    for (int c = 0; c < clouds; ++c) {
      const int sv = pick(rng);
      for (int i = 0; i < d; ++i) {
        const double z = view.support_vectors[size_t(i) * view.n_sv + sv] + 0.5 * normal(rng);
        centres[size_t(c) * d + i] = view.input_mean[i] + view.input_std[i] * z;
      }
      for (int p = 0; p < batch; ++p)
        for (int i = 0; i < d; ++i)
          x[(size_t(c) * batch + p) * d + i] =
              centres[size_t(c) * d + i] + view.input_std[i] * spread * normal(rng);
    }
    const int n = clouds * batch;
    std::vector<int32_t> fast(n), linear(n);
    // The fastest of three runs of each (the machine may be shared).
    double c_fast = 1e30, c_linear = 1e30;
    hgp::GuardLinearCounts counts;
    for (int run = 0; run < 3; ++run) {
      double cpu0 = thread_cpu_seconds();
      for (int c = 0; c < clouds; ++c)
        hgp::svm_classify_fast(view, sv_rows.data(), x.data() + size_t(c) * batch * d, batch,
                               fast.data() + size_t(c) * batch, scratch);
      c_fast = std::min(c_fast, thread_cpu_seconds() - cpu0);
      counts = hgp::GuardLinearCounts{};
      cpu0 = thread_cpu_seconds();
      for (int c = 0; c < clouds; ++c)
        hgp::guard_classify_linearised(view, sv_rows.data(), centres.data() + size_t(c) * d,
                                       x.data() + size_t(c) * batch * d, batch,
                                       linear.data() + size_t(c) * batch, &counts, scratch);
      c_linear = std::min(c_linear, thread_cpu_seconds() - cpu0);
    }
    int mismatches = 0;
    std::vector<svm_node> query(d + 1);
    for (int p = 0; p < n; ++p) {
      for (int i = 0; i < d; ++i)
        query[i] = svm_node{i + 1, (x[size_t(p) * d + i] - view.input_mean[i]) / view.input_std[i]};
      query[d].index = -1;
      const int expected = int(svm_predict(libsvm, query.data()));
      mismatches += (linear[p] != expected) + (fast[p] != expected);
    }
    std::printf("  %6.3f  %19.3f  %16.3f  %7.2fx  %12.1f%%  %13ld  %s\n", spread, c_fast / n * 1e6,
                c_linear / n * 1e6, c_fast / c_linear, 100.0 * counts.exact / n, counts.whole_batches,
                mismatches ? "NO" : "yes");
    if (mismatches) status = 1;
  }
  return status;
}

// A model file's guard at points near its support vectors (where the classes meet):
// a random support vector plus N(0, 0.5^2) per standardised input, back in raw units.
int bench_guard_of_model(const std::string& path, int points, bool linearised) {
  hgp_model* model = nullptr;
  char error[256] = "";
  if (hgp_model_load_file(path.c_str(), &model, error, sizeof(error)) != HGP_OK) {
    std::fprintf(stderr, "hgp-bench guard: %s\n", error);
    return 1;
  }
  const hgp::SvmView& view = model->view.guard;
  std::printf("guard of %s: %d classes, %d support vectors, %d inputs, %d points near support vectors\n",
              path.c_str(), view.n_class, view.n_sv, view.n_in, points);
  int status = 0;
  if (view.n_class < 2) {
    std::printf("the guard has one class (always mode %d): nothing to compare with libsvm\n", view.labels[0]);
  } else {
    const hgp::LibsvmModelOfGuard libsvm(view);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal(0, 1);
    std::uniform_int_distribution<int> pick(0, view.n_sv - 1);
    std::vector<double> x(size_t(points) * view.n_in);
    for (int p = 0; p < points; ++p) {
      const int sv = pick(rng);
      for (int i = 0; i < view.n_in; ++i) {
        const double z = view.support_vectors[size_t(i) * view.n_sv + sv] + 0.5 * normal(rng);
        x[size_t(p) * view.n_in + i] = view.input_mean[i] + view.input_std[i] * z;
      }
    }
    status = compare_guard(view, libsvm.model(), model, x, points);
    if (linearised) status |= compare_guard_linearised(view, libsvm.model(), points);
  }
  hgp_model_free(model);
  return status;
}

int bench_guard(int argc, char** argv) {
  int points = 20000;
  std::string model_path;
  bool linearised = false;
  double gamma = 0;  // 0: 1 / d
  for (int i = 2; i < argc; ++i) {
    if (parse_path(argc, argv, &i, "--model", &model_path)) continue;
    if (parse_int(argc, argv, &i, "--points", &points)) continue;
    if (!std::strcmp(argv[i], "--linearised")) {
      linearised = true;
      continue;
    }
    if (!std::strcmp(argv[i], "--gamma") && i + 1 < argc) {
      gamma = std::strtod(argv[++i], nullptr);
      continue;
    }
    std::fprintf(stderr, "hgp-bench guard: unknown option '%s'\n", argv[i]);
    return 2;
  }
  if (!model_path.empty()) return bench_guard_of_model(model_path, points, linearised);
  // An 8-class RBF C-SVC in 21-D trained here with libsvm on clustered data.
  const int d = 21, n_class = 8, n_train = 1600;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0, 1);
  std::vector<std::vector<double>> centre(n_class, std::vector<double>(d));
  for (auto& c : centre)
    for (double& v : c) v = 0.45 * normal(rng);
  std::vector<std::vector<svm_node>> nodes(n_train, std::vector<svm_node>(d + 1));
  std::vector<svm_node*> rows(n_train);
  std::vector<double> labels(n_train);
  for (int k = 0; k < n_train; ++k) {
    const int c = k % n_class;
    for (int i = 0; i < d; ++i) nodes[k][i] = svm_node{i + 1, centre[c][i] + normal(rng)};
    nodes[k][d].index = -1;
    rows[k] = nodes[k].data();
    labels[k] = c;
  }
  svm_problem problem{n_train, labels.data(), rows.data()};
  svm_parameter param{};
  param.svm_type = C_SVC;
  param.kernel_type = RBF;
  param.gamma = gamma > 0 ? gamma : 1.0 / d;
  param.C = 1;
  param.cache_size = 50;
  param.eps = 1e-3;
  param.shrinking = 1;
  svm_set_print_string_function(&silent);
  svm_model* libsvm = svm_train(&problem, &param);
  const std::vector<double> zero(d, 0.0), one(d, 1.0);
  // The same guard in a loaded model (synthetic dynamics), as a rollout sees it.
  hgp_test::SyntheticSizes sizes;
  sizes.n_inducing = 8;
  hgp::ModelSpec model_spec = hgp_test::synthetic_model(sizes, 5);
  model_spec.guard = hgp::svm_spec_from_libsvm(libsvm, d, zero, one);
  hgp_test::LoadedModel loaded(model_spec);
  if (loaded.status != HGP_OK) {
    std::fprintf(stderr, "hgp-bench guard: synthetic model did not load: %s\n", loaded.error.c_str());
    return 1;
  }
  const hgp::SvmView& view = loaded.model->view.guard;
  std::printf("guard: %d classes, %d support vectors, %d inputs, %d points\n", view.n_class, view.n_sv, d, points);
  std::vector<double> x(size_t(points) * d);
  for (double& v : x) v = 1.1 * normal(rng);
  int status = compare_guard(view, libsvm, loaded.model, x, points);
  if (linearised) status |= compare_guard_linearised(view, libsvm, points);
  svm_free_and_destroy_model(&libsvm);
  return status;
}

// Every GP of a model file (modes, then reset maps) at the 2 n_in + 1 sigma points of a
// UT around one of its inducing points (sigma 0.2 lengthscale per input), against the
// direct point-by-point evaluation of the same predictive equations.
int bench_gp_of_model(const std::string& path, int repeats) {
  hgp_model* model = nullptr;
  char error[256] = "";
  if (hgp_model_load_file(path.c_str(), &model, error, sizeof(error)) != HGP_OK) {
    std::fprintf(stderr, "hgp-bench gp: %s\n", error);
    return 1;
  }
  const hgp::ModelView& mv = model->view;
  std::printf("gps of %s: %d modes, %d reset maps; %d calls each, 2 n_in + 1 points per call\n", path.c_str(),
              mv.n_modes, mv.n_transitions, repeats);
  std::printf("%-13s %4s %5s %4s %12s %12s %10s %14s %8s %13s %14s\n", "gp", "n_in", "n_out", "m",
              "wall us/call", "CPU us/call", "GFLOP/s", "direct CPU us", "speedup", "max |dmean|", "max dvar/prior");
  std::mt19937_64 rng(3);
  double total_flops = 0, total_cpu = 0, worst_mean = 0, worst_var = 0;
  for (int g = 0; g < mv.n_modes + mv.n_transitions; ++g) {
    const bool is_mode = g < mv.n_modes;
    const hgp::GpView& view = is_mode ? mv.mode_gp[g] : mv.reset_gp[g - mv.n_modes];
    char name[32];
    if (is_mode)
      std::snprintf(name, sizeof(name), "mode %d", g);
    else
      std::snprintf(name, sizeof(name), "reset %d->%d", mv.transition_from[g - mv.n_modes],
                    mv.transition_to[g - mv.n_modes]);
    const int d = view.n_in, m = view.n_inducing, points = 2 * d + 1;
    const double* centre = view.inducing + size_t(std::uniform_int_distribution<int>(0, m - 1)(rng)) * d;
    std::vector<double> q(size_t(d) * points);
    for (int p = 0; p < points; ++p)
      for (int i = 0; i < d; ++i) {
        const double step = std::sqrt(double(d)) * 0.2 * view.lengthscale[i];
        q[size_t(p) * d + i] = centre[i] + (p == 1 + i ? step : p == 1 + d + i ? -step : 0.0);
      }
    hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(d, m, points));
    hgp::ScratchArena scratch(memory.data, memory.size);
    std::vector<double> mean(size_t(view.n_out) * points), var(size_t(view.n_out) * points);
    hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch);
    const auto start = Clock::now();
    double cpu0 = thread_cpu_seconds();
    for (int r = 0; r < repeats; ++r) hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch);
    const double wall = seconds_since(start) / repeats, cpu = (thread_cpu_seconds() - cpu0) / repeats;
    const int direct_repeats = std::max(1, repeats / 10);
    double max_mean = 0, max_var = 0;
    cpu0 = thread_cpu_seconds();
    for (int r = 0; r < direct_repeats; ++r)
      for (int o = 0; o < view.n_out; ++o)
        for (int p = 0; p < points; ++p) {
          double dm, dv;
          hgp_test::direct_gp_predict(view, q.data() + size_t(p) * d, o, &dm, &dv);
          dv += view.noise_var[o];
          max_mean = std::max(max_mean, std::fabs(dm - mean[size_t(p) * view.n_out + o]) / (1 + std::fabs(dm)));
          // Relative to the prior variance: near the data the posterior is a small difference
          // of terms of that size, and its rounding is relative to them.
          const double prior = view.signal_var[o] + view.noise_var[o];
          max_var = std::max(max_var, std::fabs(dv - var[size_t(p) * view.n_out + o]) / prior);
        }
    const double direct_cpu = (thread_cpu_seconds() - cpu0) / direct_repeats;
    const double flops = hgp::gp_predict_flops(view, points, true);
    total_flops += flops * repeats;
    total_cpu += cpu * repeats;
    worst_mean = std::max(worst_mean, max_mean);
    worst_var = std::max(worst_var, max_var);
    std::printf("%-13s %4d %5d %4d %12.2f %12.2f %10.2f %14.2f %7.1fx %13.2e %14.2e\n", name, d, view.n_out, m,
                wall * 1e6, cpu * 1e6, flops / cpu * 1e-9, direct_cpu * 1e6, direct_cpu / cpu, max_mean, max_var);
  }
  const double gemm = eigen_gemm_gflops(256);
  const bool agree = worst_mean <= 1e-9 && worst_var <= 1e-9;
  std::printf("all gps: %.2f GFLOP/s per CPU second; Eigen GEMM (256x256, same flags): %.2f GFLOP/s; ratio %.0f%%\n",
              total_flops / total_cpu * 1e-9, gemm, 100 * total_flops / total_cpu * 1e-9 / gemm);
  std::printf("agreement with the direct evaluation (|dmean| / (1 + |mean|), |dvar| / prior variance <= 1e-9): %s\n",
              agree ? "yes" : "NO");
  hgp_model_free(model);
  return agree ? 0 : 1;
}

int bench_gp(int argc, char** argv) {
  int repeats = 2000;
  std::string model_path;
  for (int i = 2; i < argc; ++i) {
    if (parse_path(argc, argv, &i, "--model", &model_path)) continue;
    if (parse_int(argc, argv, &i, "--repeats", &repeats)) continue;
    std::fprintf(stderr, "hgp-bench gp: unknown option '%s'\n", argv[i]);
    return 2;
  }
  if (!model_path.empty()) return bench_gp_of_model(model_path, repeats);
  // An exact GP on 64 points (21 inputs, 14 outputs) in the runtime's sparse form,
  // queried at 43 points (the sigma points of one UT) per call.
  const int d = 21, n_out = 14, n = 64, points = 2 * d + 1;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0, 1);
  Eigen::MatrixXd x(d, n), y(n, n_out), q(d, points);
  for (int j = 0; j < x.size(); ++j) x.data()[j] = 0.5 * normal(rng);
  for (int j = 0; j < y.size(); ++j) y.data()[j] = normal(rng);
  for (int j = 0; j < q.size(); ++j) q.data()[j] = 0.5 * normal(rng);
  hgp::GpBuildInput in;
  in.n_in = d;
  in.n_out = n_out;
  in.n_train = n;
  in.inputs = x.data();
  in.targets = y.data();
  in.output_mean.assign(n_out, 0.0);
  for (int o = 0; o < n_out; ++o) {
    hgp::GpHyper h;
    for (int i = 0; i < d; ++i) h.lengthscale.push_back(1.5 + 0.5 * std::fabs(normal(rng)));
    h.signal_var = 1;
    h.noise_var = 1e-2;
    in.hyper.push_back(h);
  }
  hgp::GpSpec spec;
  std::string error;
  if (!hgp::build_gp_spec(in, &spec, &error)) {
    std::fprintf(stderr, "hgp-bench gp: %s\n", error.c_str());
    return 1;
  }
  const hgp::GpView view = hgp_test::gp_view(spec);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(d, n, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  std::vector<double> mean(size_t(n_out) * points), var(size_t(n_out) * points);
  hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch);
  auto start = Clock::now();
  double cpu0 = thread_cpu_seconds();
  for (int r = 0; r < repeats; ++r) hgp::gp_predict(view, q.data(), points, true, mean.data(), var.data(), scratch);
  const double t_ours = seconds_since(start) / repeats, c_ours = (thread_cpu_seconds() - cpu0) / repeats;
  cpu0 = thread_cpu_seconds();
  for (int r = 0; r < repeats; ++r) hgp::gp_predict(view, q.data(), points, true, mean.data(), nullptr, scratch);
  const double c_mean_only = (thread_cpu_seconds() - cpu0) / repeats;

  // Dense exact evaluation: per output, k* by explicit distances, mean k*^T alpha,
  // variance k** - |L^-1 k*|^2 with L = chol(K + noise I) (factor precomputed too).
  std::vector<Eigen::LLT<Eigen::MatrixXd>> factors;
  std::vector<Eigen::VectorXd> alphas;
  for (int o = 0; o < n_out; ++o) {
    Eigen::MatrixXd k(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int r = 0; r < d; ++r) {
          const double t = (x(r, i) - x(r, j)) / in.hyper[o].lengthscale[r];
          s += t * t;
        }
        k(i, j) = std::exp(-0.5 * s) + (i == j ? 1e-2 : 0.0);
      }
    factors.emplace_back(k);
    alphas.push_back(factors.back().solve(y.col(o)));
  }
  double max_mean_diff = 0, max_var_diff = 0;
  Eigen::VectorXd ks(n);
  start = Clock::now();
  cpu0 = thread_cpu_seconds();
  for (int rep = 0; rep < std::max(1, repeats / 10); ++rep)
    for (int o = 0; o < n_out; ++o)
      for (int p = 0; p < points; ++p) {
        for (int j = 0; j < n; ++j) {
          double s = 0;
          for (int r = 0; r < d; ++r) {
            const double t = (q(r, p) - x(r, j)) / in.hyper[o].lengthscale[r];
            s += t * t;
          }
          ks[j] = std::exp(-0.5 * s);
        }
        const double m = ks.dot(alphas[o]);
        factors[o].matrixL().solveInPlace(ks);
        const double v = 1 - ks.squaredNorm() + 1e-2;
        if (rep == 0) {
          max_mean_diff = std::max(max_mean_diff, std::fabs(m - mean[size_t(p) * n_out + o]));
          max_var_diff = std::max(max_var_diff, std::fabs(v - var[size_t(p) * n_out + o]) / v);
        }
      }
  const double t_dense = seconds_since(start) / std::max(1, repeats / 10);
  const double c_dense = (thread_cpu_seconds() - cpu0) / std::max(1, repeats / 10);
  const double flops = hgp::gp_predict_flops(view, points, true);
  std::printf("gp: %d inputs, %d outputs, %d inducing (exact: Z = X), %d points per call\n", d, n_out, n, points);
  std::printf("                               wall us/call  CPU us/call  GFLOP/s (CPU)\n");
  std::printf("hgp gp_predict (GEMM + TRSM): %12.2f %12.2f %12.2f\n", t_ours * 1e6, c_ours * 1e6,
              flops / c_ours * 1e-9);
  std::printf("hgp gp_predict, mean only:    %12s %12.2f %12.2f  (centre-point variance costs ~this + 1/%d)\n",
              "-", c_mean_only * 1e6, hgp::gp_predict_flops(view, points, false) / c_mean_only * 1e-9, points);
  std::printf("dense exact, point by point:  %12.2f %12.2f  (%.2fx slower, CPU)\n", t_dense * 1e6, c_dense * 1e6,
              c_dense / c_ours);
  std::printf("agreement: max |mean diff| %.2e, max relative variance diff %.2e\n", max_mean_diff, max_var_diff);
  std::printf("Eigen GEMM (256x256, same flags, per CPU second): %.2f GFLOP/s\n", eigen_gemm_gflops(256));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  for (int i = 2; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help") && std::strcmp(argv[1], "daemon") != 0 && std::strcmp(argv[1], "batch") != 0) {
      usage(stdout);
      return 0;
    }
  const std::string command = argv[1];
  if (command == "daemon") return hgp_bench::bench_daemon(argc, argv);  // its own --help
  if (command == "batch") return hgp_bench::bench_batch(argc, argv);    // its own --help
  std::printf("hgp-bench: build %s\n", hgp_build_info());
  pin_to_one_core();
  if (command == "rollout") return bench_rollout(argc, argv);
  if (command == "guard") return bench_guard(argc, argv);
  if (command == "gp") return bench_gp(argc, argv);
  if (command == "samples") return hgp_bench::bench_samples(argc, argv);
  if (command == "reduction") return hgp_bench::bench_reduction(argc, argv);
  std::fprintf(stderr, "hgp-bench: unknown subcommand '%s' (rollout, guard, gp, samples, reduction, daemon)\n", command.c_str());
  return 2;
}
