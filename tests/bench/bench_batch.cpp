// bench_batch.cpp - `hgp-bench batch`: what a planner pays to score N candidate policies
// through hgpd: one batch request with a cost reply, beside N single requests of today's
// kind (full mixture replies, with as many outstanding as hgpd queues), in the same run on
// the same daemon.
//
// Like `hgp-bench daemon` it starts its own hgpd inside a private network namespace made
// with `unshare --net` (loopback multicast, ttl=0), so no traffic leaves it. Candidates:
// the scenario's policy with its gain scaled by 0.8..1.2 and its offsets shifted; one gain
// per candidate (its first step's), the scenario's offsets and noise per step. Cost:
// quadratic, the scenario's mean x0 as the target, Q = I, R = 0.01 I. The batch asks for
// --propagation, --mc-samples and --max-components (--exact: served at exactly that rung or
// refused); the single requests ask for the same samples and components (they have no
// propagation: always the UT). Latency is send to decoded reply; medians, 90th
// percentiles and the fastest over --repeats. --local computes the same batch in this
// process instead, on one thread and candidate by candidate as an hgpd worker does (the
// message encoded, validated and decoded by hgpd's own code): hgpd's compute without the
// daemon, a run that callgrind or perf can take apart.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "batch_client.hpp"
#include "batch_values.hpp"
#include "bench_timing.hpp"
#include "clock.hpp"
#include "private_netns.hpp"
#include "propagation.hpp"
#include "request_builder.hpp"
#include "rollout_client.hpp"
#include "scenario.hpp"

namespace hgp_bench {
namespace {

struct BatchBenchOptions {
  std::string model, scenario, hgpd;
  int candidates = 64, horizon = 0, repeats = 20, workers = 2, deadline_ms = 30000, mc_samples = 0;
  int max_components = 0;
  int8_t propagation = HGP_PROPAGATE_UNSCENTED;
  bool exact = false, in_namespace = false, local = false;
};

void usage() {
  std::printf(
      "usage: hgp-bench batch --model FILE --scenario FILE [options]\n"
      "  Starts hgpd in a private network namespace and times, per repeat, one batch request of\n"
      "  --candidates policies with a cost reply and the same number of single requests of\n"
      "  today's kind (full replies, up to 2 per worker outstanding).\n"
      "  --candidates N (64)  --horizon T (the scenario's)  --repeats R (20)  --workers W (2)\n"
      "  --deadline-ms D (30000, per request)  --hgpd PATH\n"
      "  --local              no hgpd: the same batch computed here on one thread, candidate by\n"
      "                       candidate as a worker does (thread CPU per batch and candidate-step)\n"
      "  The rung asked for (the single requests ask for the same samples and components):\n"
      "  --mc-samples S (hgpd's)  --max-components K (hgpd's)\n"
      "  --propagation P      the batch's: unscented (default), centre or linearised\n"
      "  --exact              exact-or-refuse: the batch served at exactly this rung or refused\n"

      "  The output names the rung that served the batch (hgpd may degrade a batch without\n"
      "  --exact).\n");
}

bool parse(int argc, char** argv, BatchBenchOptions* o, std::string* error) {
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    auto number = [&](int* out) {
      std::string v;
      if (!value(&v)) return false;
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (!end || *end || n < 0 || n > 1000000) return false;
      *out = int(n);
      return true;
    };
    bool ok = true;
    if (a == "--model") ok = value(&o->model);
    else if (a == "--scenario") ok = value(&o->scenario);
    else if (a == "--hgpd") ok = value(&o->hgpd);
    else if (a == "--candidates") ok = number(&o->candidates);
    else if (a == "--horizon") ok = number(&o->horizon);
    else if (a == "--repeats") ok = number(&o->repeats);
    else if (a == "--workers") ok = number(&o->workers);
    else if (a == "--deadline-ms") ok = number(&o->deadline_ms);
    else if (a == "--mc-samples") ok = number(&o->mc_samples);
    else if (a == "--max-components") ok = number(&o->max_components);
    else if (a == "--exact") o->exact = true;
    else if (a == "--local") o->local = true;
    else if (a == "--propagation") {
      std::string name;
      ok = value(&name) && hgpd::parse_propagation(name, &o->propagation);
      if (!ok) {
        *error = "bad --propagation " + name + " (" + hgpd::propagation_names() + ")";
        return false;
      }
    }    else if (a == "--in-namespace") o->in_namespace = true;
    else {
      *error = "unknown option " + a;
      return false;
    }
    if (!ok) {
      *error = "bad value for " + a;
      return false;
    }
  }
  if (o->model.empty() || o->scenario.empty()) {
    *error = "--model and --scenario are required";
    return false;
  }
  if (o->candidates < 1 || o->candidates > 64 || o->repeats < 1) {
    *error = "--candidates must be 1..64 and --repeats >= 1";
    return false;
  }
  return true;
}

hgp::rollout_batch_request_t batch_from(const hgp::rollout_request_t& single, int candidates, int seed,
                                        int8_t propagation, bool exact) {
  hgp::rollout_batch_request_t b;
  b.version = 2;
  b.n_x = single.n_x;
  b.n_u = single.n_u;
  b.horizon = single.horizon;
  b.x0_mean = single.x0_mean;
  b.x0_cov = single.x0_cov;
  b.initial_mode = single.initial_mode;
  b.n_candidates = candidates;
  b.policy_steps = single.policy_steps;
  b.gain_steps = 1;
  b.K.resize(size_t(candidates));
  b.k.resize(size_t(candidates));
  for (int c = 0; c < candidates; ++c) {
    const double scale = 0.8 + 0.4 * double(c) / double(std::max(1, candidates - 1));
    b.K[size_t(c)].assign(1, single.K[0]);
    for (auto& row : b.K[size_t(c)][0])
      for (double& v : row) v *= scale;
    b.k[size_t(c)] = single.k;
    for (auto& step : b.k[size_t(c)])
      for (double& v : step) v += 0.01 * (c % 5 - 2);
  }
  b.S = single.S;
  b.n_u_bounds = single.n_u_bounds;
  b.u_min = single.u_min;
  b.u_max = single.u_max;
  b.mc_samples = single.mc_samples;
  b.max_components = single.max_components;
  b.deadline_us = single.deadline_us;
  b.seed = seed;
  b.ut_alpha = b.ut_beta = b.ut_kappa = 0;
  b.propagation = propagation;
  b.exact = exact ? 1 : 0;
  b.reply_mode = hgp::rollout_batch_request_t::REPLY_COST;
  b.cost_kind = hgp::rollout_batch_request_t::COST_QUADRATIC;
  b.cost_per_step = 0;
  b.n_targets = 1;
  b.x_target.assign(1, single.x0_mean);
  const size_t n = size_t(single.n_x), m = size_t(single.n_u);
  b.x_weight.assign(n, std::vector<double>(n, 0.0));
  for (size_t i = 0; i < n; ++i) b.x_weight[i][i] = 1.0;
  b.n_u_target = 0;
  b.n_u_weight = single.n_u;
  b.u_weight.assign(m, std::vector<double>(m, 0.0));
  for (size_t i = 0; i < m; ++i) b.u_weight[i][i] = 0.01;
  return b;
}

// --local: the batch hgpd would compute, here on one thread; thread CPU per batch.
int bench_batch_local(const BatchBenchOptions& o, const hgp::Scenario& scenario) {
  char message[256];
  hgp_model* model = nullptr;
  if (hgp_model_load_file(o.model.c_str(), &model, message, sizeof(message)) != HGP_OK) {
    std::fprintf(stderr, "hgp-bench batch: %s\n", message);
    return 2;
  }
  hgp_model_info info{};
  hgp_model_get_info(model, &info);
  hgpd::RequestOptions ro;
  ro.horizon = o.horizon;
  ro.mc_samples = o.mc_samples;
  ro.max_components = o.max_components;
  ro.deadline_us = o.deadline_ms * 1000;
  ro.initial_mode = -2;
  const hgp::rollout_request_t single = hgpd::build_request(scenario, ro);
  // hgpd's defaults where the request leaves the rung to it (0).
  const hgp_limits limits{single.horizon, o.max_components > 0 ? o.max_components : 4,
                          o.mc_samples > 0 ? o.mc_samples : 256};
  const hgpd::RequestLimits request_limits{info.n_x, info.n_u, info.n_modes, limits.max_horizon,
                                           limits.max_segments, limits.mc_samples};
  hgp_workspace* workspace = nullptr;
  if (hgp_workspace_new(model, &limits, &workspace) != HGP_OK) {
    std::fprintf(stderr, "hgp-bench batch: no workspace for these limits\n");
    hgp_model_free(model);
    return 1;
  }
  hgpd::BatchValues values(request_limits);
  std::vector<double> gains(size_t(hgpd::max_policy_steps(request_limits)) * size_t(info.n_x) * size_t(info.n_u));
  const size_t summary_bytes = hgp_cost_summary_size(single.horizon);
  std::vector<double> summary_memory(summary_bytes / sizeof(double) + 1);
  hgp_cost_summary summary{};
  hgp_cost_summary_bind(&summary, single.horizon, summary_memory.data(), summary_bytes);
  std::vector<double> batch_ms, candidate_step_us;
  double segment_steps = 0, exact_samples = 0, samples = 0;
  int failed = 0;
  for (int rep = -1; rep < o.repeats; ++rep) {  // repeat -1 warms up, not counted
    hgp::rollout_batch_request_t b = batch_from(single, o.candidates, 1000 + rep, o.propagation, o.exact);
    b.request_id = rep + 2;
    b.reply_channel = "HGP_BENCH_LOCAL";
    std::vector<uint8_t> bytes(size_t(b.getEncodedSize()));
    b.encode(bytes.data(), 0, int(bytes.size()));
    hgpd::RequestView view;
    hgpd::Validation checked;
    hgp_batch_request request;
    hgpd::validate_request(bytes.data(), bytes.size(), request_limits, &view, &checked);
    if (!checked.ok() || !values.decode(bytes.data(), view, &request, &checked)) {
      std::fprintf(stderr, "hgp-bench batch: the batch was refused: %s\n", checked.message);
      hgp_workspace_free(workspace);
      hgp_model_free(model);
      return 1;
    }
    request.base.deadline_ns = 0;
    if (request.base.mc_samples == 0) request.base.mc_samples = limits.mc_samples;
    if (request.base.max_segments == 0) request.base.max_segments = limits.max_segments;
    const int64_t t0 = hgp::thread_cpu_ns();
    int64_t steps = 0;
    for (int c = 0; c < o.candidates; ++c) {  // as Worker::compute_candidates
      hgp_batch_request one = request;
      const hgp_policy policy = values.candidate(c, gains.data());
      one.n_candidates = 1;
      one.policies = &policy;
      hgp_batch_stats stats{};
      if (hgp_rollout_batch(model, workspace, &one, nullptr, nullptr, &summary, &stats) != HGP_OK) ++failed;
      steps += stats.rollout.steps_completed;
      if (rep >= 0) {
        segment_steps += double(stats.segment_steps);
        samples += double(stats.rollout.guard_samples);
        exact_samples += double(stats.rollout.guard_exact_samples);
      }
    }
    const double ms = double(hgp::thread_cpu_ns() - t0) * 1e-6;
    if (rep >= 0) {
      batch_ms.push_back(ms);
      candidate_step_us.push_back(ms * 1e3 / double(std::max<int64_t>(1, steps)));
    }
  }
  hgp_workspace_free(workspace);
  hgp_model_free(model);
  const double per_batch = double(o.repeats) * double(o.candidates);
  std::printf("hgp-bench batch --local: %d candidates x T = %d, %d repeats, one thread; %d samples, %d "
              "components, %s propagation%s\n",
              o.candidates, single.horizon, o.repeats, limits.mc_samples, limits.max_segments,
              hgpd::propagation_name(o.propagation), o.exact ? ", exact" : "");
  std::printf("  thread CPU per batch: median %.1f ms, p90 %.1f ms, fastest %.1f ms; per candidate-step median "
              "%.2f us; %.2f components per step, %.1f %% of guard samples by the exact path; %d candidates failed\n",
              percentile(batch_ms, 0.5), percentile(batch_ms, 0.9), fastest(batch_ms), percentile(candidate_step_us, 0.5),
              segment_steps / (per_batch * single.horizon), 100.0 * exact_samples / std::max(1.0, samples), failed);
  return failed == 0 ? 0 : 1;
}

}  // namespace

int bench_batch(int argc, char** argv) {
  BatchBenchOptions o;
  std::string error;
  for (int i = 2; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help")) {
      usage();
      return 0;
    }
  if (!parse(argc, argv, &o, &error)) {
    std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
    return 2;
  }
  if (o.local) {
    hgp::Scenario scenario;
    if (!hgp::read_scenario(o.scenario, &scenario, &error)) {
      std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
      return 2;
    }
    return bench_batch_local(o, scenario);
  }
  if (!in_private_netns()) {
    reexec_in_private_netns(argc, argv, o.in_namespace ? "" : "--in-namespace", &error);
    std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
    return 1;
  }
  hgp::Scenario scenario;
  if (!hgp::read_scenario(o.scenario, &scenario, &error)) {
    std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
    return 2;
  }
  const std::string url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
  if (o.hgpd.empty()) o.hgpd = hgpd_beside_self();
  char log_path[] = "/tmp/hgp-bench-batch-hgpd-XXXXXX";
  const int log_fd = mkstemp(log_path);
  if (log_fd < 0) return 1;
  const std::string workers = std::to_string(o.workers), deadline = std::to_string(o.deadline_ms);
  const pid_t daemon_pid = fork();
  if (daemon_pid == 0) {
    dup2(log_fd, 2);
    execl(o.hgpd.c_str(), o.hgpd.c_str(), "--model", o.model.c_str(), "--lcm-url", url.c_str(), "--workers",
          workers.c_str(), "--deadline-ms", deadline.c_str(), (char*)nullptr);
    _exit(127);
  }
  close(log_fd);
  bool ready = false;
  std::string log_text;
  for (int i = 0; i < 1200 && !ready; ++i) {
    std::ifstream f(log_path);
    log_text.assign((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    ready = log_text.find("serving on") != std::string::npos;
    int status = 0;
    if (!ready && waitpid(daemon_pid, &status, WNOHANG) == daemon_pid) break;
    if (!ready) usleep(50000);
  }
  auto stop = [&]() {
    kill(daemon_pid, SIGTERM);
    int status = 0;
    waitpid(daemon_pid, &status, 0);
    unlink(log_path);
  };
  if (!ready) {
    std::fprintf(stderr, "hgp-bench batch: hgpd did not start:\n%s", log_text.c_str());
    stop();
    return 1;
  }
  const size_t at = log_text.find("cost model: ");
  if (at != std::string::npos) std::printf("%s\n", log_text.substr(at, log_text.find('\n', at) - at).c_str());

  hgpd::RequestOptions ro;
  ro.horizon = o.horizon;
  ro.mc_samples = o.mc_samples;
  ro.max_components = o.max_components;
  ro.deadline_us = o.deadline_ms * 1000;
  ro.initial_mode = -2;  // from the guard at the initial mean: no client-side model
  hgp::rollout_request_t single = hgpd::build_request(scenario, ro);
  hgpd::RolloutClient singles;
  hgpd::BatchClient batches;
  if (!singles.open(url, url, &error) || !batches.open(url, &error)) {
    std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
    stop();
    return 1;
  }
  std::vector<double> batch_ms, batch_compute_ms, singles_ms;
  size_t batch_request_bytes = 0, batch_reply_bytes = 0, single_request_bytes = 0;
  double single_reply_bytes = 0;
  long batch_bad = 0, single_bad = 0;
  std::string last_message;
  int32_t rung_samples = 0, rung_components = 0, rung_propagation = 0;
  for (int rep = -1; rep < o.repeats; ++rep) {  // repeat -1 warms up, not counted
    // One batch of N candidates, cost reply.
    hgp::rollout_batch_request_t b = batch_from(single, o.candidates, 1000 + rep, o.propagation, o.exact);
    int64_t id = 0;
    const int64_t t0 = hgp::monotonic_ns();
    hgpd::BatchResponse reply;
    size_t reply_bytes = 0;
    if (!batches.send(&b, &id, &batch_request_bytes, &error) ||
        !batches.wait(id, 10000 + o.deadline_ms, &reply, &reply_bytes, &error)) {
      std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
      stop();
      return 1;
    }
    const double ms = double(hgp::monotonic_ns() - t0) * 1e-6;
    const bool served = reply.status == hgpd::ResponseStatus::kOk && reply.n_candidates == o.candidates;
    if (rep >= 0) {
      batch_ms.push_back(ms);
      batch_compute_ms.push_back(double(reply.compute_us) * 1e-3);
      batch_bad += served ? 0 : 1;
      batch_reply_bytes = reply_bytes;
      rung_samples = reply.mc_samples;
      rung_components = reply.max_components;
      rung_propagation = reply.variance_at_centre;
      if (!served) std::printf("  batch not fully served: %s\n", reply.message.c_str());
    }
    // N single requests of today's kind, at most hgpd's queue capacity (2 per worker)
    // outstanding, so none is refused for a full queue.
    const int window = 2 * o.workers;
    std::vector<int64_t> ids(size_t(o.candidates));
    const int64_t s0 = hgp::monotonic_ns();
    long bad = 0;
    double bytes = 0;
    int sent = 0, done = 0;
    while (done < o.candidates) {
      while (sent < o.candidates && sent - done < window) {
        hgp::rollout_request_t r = single;
        r.seed = 1000 + rep;
        const double scale = 0.8 + 0.4 * double(sent) / double(std::max(1, o.candidates - 1));
        for (auto& step : r.K)
          for (auto& row : step)
            for (double& v : row) v = v * scale;
        if (!singles.send(&r, &ids[size_t(sent)], &error)) {
          std::fprintf(stderr, "hgp-bench batch: %s\n", error.c_str());
          stop();
          return 1;
        }
        if (sent == 0) single_request_bytes = size_t(r.getEncodedSize());
        ++sent;
      }
      hgpd::RolloutResponse resp;
      if (!singles.wait(ids[size_t(done)], 10000 + o.deadline_ms, &resp, &error)) {
        std::fprintf(stderr, "hgp-bench batch: single request: %s\n", error.c_str());
        stop();
        return 1;
      }
      ++done;
      bad += resp.status == hgpd::ResponseStatus::kOk ? 0 : 1;
      if (resp.status != hgpd::ResponseStatus::kOk) last_message = resp.message;
      const size_t total = resp.weight.size(), n = size_t(resp.n_x);
      bytes += double(200 + 4 * resp.n_components.size() + total * (12 + 8 * n + 8 * n * (n + 1) / 2));
    }
    if (rep >= 0) {
      singles_ms.push_back(double(hgp::monotonic_ns() - s0) * 1e-6);
      single_bad += bad;
      single_reply_bytes = bytes / o.candidates;
    }
  }
  stop();
  std::printf("hgp-bench batch: %d candidates x T = %d, %d repeats, hgpd --workers %d; asked %d samples, %d "
              "components (0: hgpd's), %s propagation%s; served at %d samples, %d components, %s propagation\n",
              o.candidates, single.horizon, o.repeats, o.workers, o.mc_samples, o.max_components,
              hgpd::propagation_name(o.propagation), o.exact ? ", exact" : "", rung_samples, rung_components,
              hgpd::propagation_name(rung_propagation));
  std::printf("  batch (cost reply):   median %.1f ms, p90 %.1f ms, fastest %.1f ms end to end (hgpd compute median "
              "%.1f ms); request %zu B, reply %zu B; %ld not fully served\n",
              percentile(batch_ms, 0.5), percentile(batch_ms, 0.9), fastest(batch_ms), percentile(batch_compute_ms, 0.5),
              batch_request_bytes, batch_reply_bytes, batch_bad);
  std::printf("  %d single requests:  median %.1f ms, p90 %.1f ms, fastest %.1f ms for all replies; request %zu B, "
              "reply about %.0f B each; %ld not ok\n",
              o.candidates, percentile(singles_ms, 0.5), percentile(singles_ms, 0.9), fastest(singles_ms),
              single_request_bytes, single_reply_bytes, single_bad);
  if (!last_message.empty()) std::printf("  last message: %s\n", last_message.c_str());
  return 0;
}

}  // namespace hgp_bench
