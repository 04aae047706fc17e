// hgp-plan: a cross-entropy planner (CEM) over a linear policy's parameters that scores
// every population with one batch cost request to hgpd. An example to copy: the planner
// needs no model of its own, only hgpd's expected costs.
//
// The scenario's policy u_t = K_t x_t + k_t + e_t is the starting point (the hand-tuned
// controller). A candidate is (gain scale s, offset shift d): K_t -> s K_t, k_t -> k_t + d
// (d one per action). Each iteration draws --candidates of them from a Gaussian, asks hgpd
// for their expected quadratic cost toward --target (the state target; velocity and the rest
// toward 0) in one batch with one seed (common random numbers: the hand-tuned controller is
// candidate 0 of every batch, so its cost is comparable with the others'), and refits the
// Gaussian to the --elite best. Prints each iteration's best and the hand-tuned cost.
// With --simulate N (the sliding mass only: 2 states, 1 action) both policies are then run
// N times in the true dynamics (sim/src/sliding_mass.hpp) and their mean cost printed beside
// the prediction.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "batch_client.hpp"
#include "request_builder.hpp"
#include "scenario.hpp"
#include "sliding_mass.hpp"

namespace {

struct PlanOptions {
  std::string scenario, lcm_url, policy_out;
  std::vector<double> target;   // (n_x); default the scenario's mean x0
  int candidates = 64, elite = 8, iterations = 6, mc_samples = 0, deadline_ms = 30000, simulate = 0;
  uint64_t seed = 1;
  double action_weight = 0.01;
};

void usage() {
  std::printf(
      "usage: hgp-plan --scenario FILE --lcm-url URL [options]\n"
      "  Cross-entropy search over (gain scale, offset shift) of the scenario's policy, each\n"
      "  population scored by one batch cost request to the hgpd at URL (ttl=0).\n"
      "  --target X0,X1,..   state target (default: the scenario's x0_mean)\n"
      "  --candidates N (64)  --elite E (8)  --iterations I (6)  --seed S (1)\n"
      "  --mc-samples S (hgpd's)  --deadline-ms D (30000)  --action-weight R (0.01)\n"
      "  --policy-out FILE    write the best policy as a scenario policy (JSON)\n"
      "  --simulate N         sliding mass only: N trials of each policy in the true dynamics\n");
}

bool parse(int argc, char** argv, PlanOptions* o, std::string* error) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help") {
      usage();
      std::exit(0);
    }
    if (i + 1 >= argc) {
      *error = "missing value for " + a;
      return false;
    }
    const std::string v = argv[++i];
    char* end = nullptr;
    if (a == "--scenario") o->scenario = v;
    else if (a == "--lcm-url") o->lcm_url = v;
    else if (a == "--policy-out") o->policy_out = v;
    else if (a == "--target") {
      size_t at = 0;
      while (at <= v.size()) {
        const size_t comma = v.find(',', at);
        const std::string part = v.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        const double x = std::strtod(part.c_str(), &end);
        if (part.empty() || *end || !std::isfinite(x)) {
          *error = "bad --target " + v;
          return false;
        }
        o->target.push_back(x);
        if (comma == std::string::npos) break;
        at = comma + 1;
      }
    } else if (a == "--action-weight") {
      o->action_weight = std::strtod(v.c_str(), &end);
      if (*end || !(o->action_weight >= 0)) {
        *error = "bad --action-weight " + v;
        return false;
      }
    } else {
      const long n = std::strtol(v.c_str(), &end, 10);
      if (*end || n < 0 || n > 1000000) {
        *error = "bad value for " + a;
        return false;
      }
      if (a == "--candidates") o->candidates = int(n);
      else if (a == "--elite") o->elite = int(n);
      else if (a == "--iterations") o->iterations = int(n);
      else if (a == "--mc-samples") o->mc_samples = int(n);
      else if (a == "--deadline-ms") o->deadline_ms = int(n);
      else if (a == "--seed") o->seed = uint64_t(n);
      else if (a == "--simulate") o->simulate = int(n);
      else {
        *error = "unknown option " + a;
        return false;
      }
    }
  }
  if (o->scenario.empty() || o->lcm_url.empty()) {
    *error = "--scenario and --lcm-url are required";
    return false;
  }
  if (o->lcm_url.find("ttl=0") == std::string::npos) {
    *error = "--lcm-url must keep ttl=0";
    return false;
  }
  if (o->candidates < 2 || o->candidates > 64 || o->elite < 1 || o->elite >= o->candidates) {
    *error = "--candidates must be 2..64 and --elite 1..candidates-1";
    return false;
  }
  return true;
}

// Mean and standard error of the planner's cost over `trials` runs of the policy scaled by
// `scale` and shifted by `shift` in the sliding mass's true dynamics, x_0 ~ p(x_0) of the
// scenario, the policy's own noise: the same cost hgpd predicts.
void simulate_cost(const hgp::rollout_request_t& base, double scale, double shift, const std::vector<double>& target,
                   double action_weight, int trials, uint64_t seed, double* mean, double* se) {
  hgp::SlidingMassParams params;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const double c00 = base.x0_cov[0][0], c01 = base.x0_cov[0][1], c11 = base.x0_cov[1][1];
  const double l00 = std::sqrt(c00), l10 = c01 / l00, l11 = std::sqrt(std::max(0.0, c11 - l10 * l10));
  double sum = 0, sum2 = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const double z0 = normal(rng), z1 = normal(rng);
    hgp::SlidingMassState x;
    x.position = base.x0_mean[0] + l00 * z0;
    x.velocity = base.x0_mean[1] + l10 * z0 + l11 * z1;
    double cost = 0;
    for (int t = 0; t <= base.horizon; ++t) {
      const double dp = x.position - target[0], dv = x.velocity - target[1];
      cost += dp * dp + dv * dv;
      if (t == base.horizon) break;
      const size_t step = base.policy_steps == 1 ? 0 : size_t(t);
      const double u = scale * (base.K[step][0][0] * x.position + base.K[step][0][1] * x.velocity) +
                       base.k[step][0] + shift + std::sqrt(base.S[step][0][0]) * normal(rng);
      cost += action_weight * u * u;
      x = hgp::sliding_mass_step(params, x, u);
    }
    sum += cost;
    sum2 += cost * cost;
  }
  *mean = sum / trials;
  *se = std::sqrt(std::max(0.0, sum2 / trials - *mean * *mean) / trials);
}

}  // namespace

int main(int argc, char** argv) {
  PlanOptions o;
  std::string error;
  if (!parse(argc, argv, &o, &error)) {
    std::fprintf(stderr, "hgp-plan: %s\n", error.c_str());
    return 2;
  }
  hgp::Scenario scenario;
  if (!hgp::read_scenario(o.scenario, &scenario, &error)) {
    std::fprintf(stderr, "hgp-plan: %s\n", error.c_str());
    return 2;
  }
  const int n = scenario.n_x, m = scenario.n_u;
  if (o.target.empty()) o.target = scenario.x0_mean;
  if (int(o.target.size()) != n) {
    std::fprintf(stderr, "hgp-plan: --target has %zu values, the scenario's state %d\n", o.target.size(), n);
    return 2;
  }
  hgpd::RequestOptions ro;
  ro.initial_mode = -2;  // hgpd takes it from the guard: the planner has no model
  ro.mc_samples = o.mc_samples;
  ro.deadline_us = o.deadline_ms * 1000;
  const hgp::rollout_request_t base = hgpd::build_request(scenario, ro);
  hgpd::BatchClient client;
  if (!client.open(o.lcm_url, &error)) {
    std::fprintf(stderr, "hgp-plan: %s\n", error.c_str());
    return 1;
  }
  // The search distribution over theta = (scale, d_0 .. d_{m-1}).
  const int dims = 1 + m;
  std::vector<double> mean(size_t(dims), 0.0), sd(size_t(dims), 1.0);
  mean[0] = 1.0;
  sd[0] = 0.5;
  for (int a = 0; a < m; ++a) {
    double offset_scale = 0;
    for (const auto& step : base.k) offset_scale = std::max(offset_scale, std::fabs(step[size_t(a)]));
    sd[size_t(1 + a)] = std::max(0.1, 0.5 * offset_scale);
  }
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal;
  std::vector<std::vector<double>> theta(size_t(o.candidates), std::vector<double>(size_t(dims)));
  std::vector<double> best(mean);
  double best_cost = INFINITY, hand_cost = NAN, hand_sd = NAN, best_sd = NAN;
  int best_iteration = 0;
  for (int it = 0; it < o.iterations; ++it) {
    for (int c = 0; c < o.candidates; ++c)
      for (int j = 0; j < dims; ++j)
        theta[size_t(c)][size_t(j)] =
            c == 0 ? (j == 0 ? 1.0 : 0.0) : mean[size_t(j)] + sd[size_t(j)] * normal(rng);  // 0: hand-tuned
    hgp::rollout_batch_request_t b;
    b.version = 1;
    b.n_x = n;
    b.n_u = m;
    b.horizon = base.horizon;
    b.x0_mean = base.x0_mean;
    b.x0_cov = base.x0_cov;
    b.initial_mode = base.initial_mode;
    b.n_candidates = o.candidates;
    b.policy_steps = base.policy_steps;
    b.gain_steps = base.policy_steps;
    b.K.resize(size_t(o.candidates));
    b.k.resize(size_t(o.candidates));
    for (int c = 0; c < o.candidates; ++c) {
      b.K[size_t(c)] = base.K;
      for (auto& step : b.K[size_t(c)])
        for (auto& row : step)
          for (double& v : row) v *= theta[size_t(c)][0];
      b.k[size_t(c)] = base.k;
      for (auto& step : b.k[size_t(c)])
        for (int a = 0; a < m; ++a) step[size_t(a)] += theta[size_t(c)][size_t(1 + a)];
    }
    b.S = base.S;
    b.n_u_bounds = base.n_u_bounds;
    b.u_min = base.u_min;
    b.u_max = base.u_max;
    b.mc_samples = base.mc_samples;
    b.max_components = 0;
    b.deadline_us = base.deadline_us;
    b.seed = int64_t(o.seed * 1000 + uint64_t(it));
    b.ut_alpha = b.ut_beta = b.ut_kappa = 0;
    b.exact = 0;
    b.reply_mode = hgp::rollout_batch_request_t::REPLY_COST;
    b.cost_kind = hgp::rollout_batch_request_t::COST_QUADRATIC;
    b.cost_per_step = 0;
    b.n_targets = 1;
    b.x_target = {o.target};
    b.x_weight.assign(size_t(n), std::vector<double>(size_t(n), 0.0));
    for (int i = 0; i < n; ++i) b.x_weight[size_t(i)][size_t(i)] = 1.0;
    b.n_u_target = 0;
    b.n_u_weight = o.action_weight > 0 ? m : 0;
    b.u_weight.assign(size_t(b.n_u_weight), std::vector<double>(size_t(b.n_u_weight), 0.0));
    for (int a = 0; a < b.n_u_weight; ++a) b.u_weight[size_t(a)][size_t(a)] = o.action_weight;
    int64_t id = 0;
    hgpd::BatchResponse reply;
    if (!client.send(&b, &id, nullptr, &error) || !client.wait(id, o.deadline_ms + 10000, &reply, nullptr, &error)) {
      std::fprintf(stderr, "hgp-plan: %s\n", error.c_str());
      return 1;
    }
    if (reply.n_candidates != o.candidates) {
      std::fprintf(stderr, "hgp-plan: hgpd answered %d of %d candidates: %s\n", reply.n_candidates,
                   o.candidates, reply.message.c_str());
      return 1;
    }
    std::vector<int> order(size_t(o.candidates));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int a, int c) { return reply.cost_mean[size_t(a)] < reply.cost_mean[size_t(c)]; });
    if (reply.cost_mean[size_t(order[0])] < best_cost) {
      best_cost = reply.cost_mean[size_t(order[0])];
      best_sd = reply.cost_sd[size_t(order[0])];
      best = theta[size_t(order[0])];
      best_iteration = it + 1;
      hand_cost = reply.cost_mean[0];  // the same batch: the same random numbers
      hand_sd = reply.cost_sd[0];
    }
    for (int j = 0; j < dims; ++j) {
      double s = 0, s2 = 0;
      for (int e = 0; e < o.elite; ++e) s += theta[size_t(order[size_t(e)])][size_t(j)];
      const double mu = s / o.elite;
      for (int e = 0; e < o.elite; ++e) {
        const double d = theta[size_t(order[size_t(e)])][size_t(j)] - mu;
        s2 += d * d;
      }
      mean[size_t(j)] = mu;
      sd[size_t(j)] = std::max(1e-3, std::sqrt(s2 / o.elite));
    }
    std::printf("iteration %d: best expected cost %.3f (scale %.3f, offset shift %.3f%s), hand-tuned %.3f; "
                "hgpd %lld ms, rung %d samples / %d components; reply %zu candidates\n",
                it + 1, reply.cost_mean[size_t(order[0])], theta[size_t(order[0])][0],
                theta[size_t(order[0])][1], m > 1 ? ", .." : "", reply.cost_mean[0],
                static_cast<long long>(reply.compute_us / 1000), reply.mc_samples, reply.max_components,
                reply.cost_mean.size());
  }
  std::printf("best: scale %.4f, offset shift", best[0]);
  for (int a = 0; a < m; ++a) std::printf(" %.4f", best[size_t(1 + a)]);
  std::printf("; expected cost %.3f (sd bound %.3f) against the hand-tuned controller's %.3f (%.3f) in "
              "the same batch (iteration %d)\n",
              best_cost, best_sd, hand_cost, hand_sd, best_iteration);
  if (o.simulate > 0) {
    if (n != 2 || m != 1) {
      std::fprintf(stderr, "hgp-plan: --simulate is for the sliding mass (2 states, 1 action)\n");
      return 2;
    }
    double hand_mean = 0, hand_se = 0, best_mean = 0, best_se = 0;
    simulate_cost(base, 1.0, 0.0, o.target, o.action_weight, o.simulate, o.seed + 7, &hand_mean, &hand_se);
    simulate_cost(base, best[0], best[1], o.target, o.action_weight, o.simulate, o.seed + 7, &best_mean, &best_se);
    std::printf("simulated (%d trials, sliding mass): hand-tuned %.3f +- %.3f (predicted %.3f), planned %.3f +- "
                "%.3f (predicted %.3f)\n",
                o.simulate, hand_mean, hand_se, hand_cost, best_mean, best_se, best_cost);
  }
  if (!o.policy_out.empty()) {
    std::ofstream out(o.policy_out);
    out.precision(17);
    out << "{\"K\": [";
    for (size_t t = 0; t < base.K.size(); ++t) {
      out << (t ? ", " : "") << "[";
      for (size_t a = 0; a < base.K[t].size(); ++a) {
        out << (a ? ", " : "") << "[";
        for (size_t j = 0; j < base.K[t][a].size(); ++j) out << (j ? ", " : "") << best[0] * base.K[t][a][j];
        out << "]";
      }
      out << "]";
    }
    out << "], \"k\": [";
    for (size_t t = 0; t < base.k.size(); ++t) {
      out << (t ? ", " : "") << "[";
      for (size_t a = 0; a < base.k[t].size(); ++a) out << (a ? ", " : "") << base.k[t][a] + best[1 + a];
      out << "]";
    }
    out << "], \"S\": [";
    for (size_t t = 0; t < base.S.size(); ++t) {
      out << (t ? ", " : "") << "[";
      for (size_t a = 0; a < base.S[t].size(); ++a) {
        out << (a ? ", " : "") << "[";
        for (size_t j = 0; j < base.S[t][a].size(); ++j) out << (j ? ", " : "") << base.S[t][a][j];
        out << "]";
      }
      out << "]";
    }
    out << "]}\n";
    if (!out) {
      std::fprintf(stderr, "hgp-plan: cannot write %s\n", o.policy_out.c_str());
      return 1;
    }
  }
  return 0;
}
