// hgp-plan: a cross-entropy planner (CEM) over a linear policy's parameters that scores
// every population with one batch cost request to hgpd. An example to copy: the planner
// needs no model of its own, only hgpd's expected costs.
//
// The candidates (planner/policy_family.hpp) are the scenario's policy (the hand-tuned
// controller) with its gains scaled by s about its set point and an offset trajectory d(t)
// added. Each iteration draws --candidates of them from a diagonal Gaussian
// (planner/cross_entropy.hpp), asks hgpd for their expected cost (planner/plan_cost.hpp) in
// one batch with one seed (common random numbers: the hand-tuned controller is candidate 0
// of every batch, so its cost is comparable with the others'), and refits the Gaussian to
// the --elite best. Then the hand-tuned and the best policy are scored again, at
// --eval-mc-samples, per step and with their predicted moments, for --report.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch_client.hpp"
#include "planner/cross_entropy.hpp"
#include "planner/plan_cost.hpp"
#include "planner/policy_family.hpp"
#include "output_file.hpp"
#include "propagation.hpp"
#include "scenario.hpp"

namespace {

struct PlanOptions {
  std::string scenario, lcm_url, policy_out, cost_file, report;
  std::vector<double> target;  // (n_x); default the scenario's mean x0
  int candidates = 64, elite = 8, iterations = 6, mc_samples = 0, eval_mc_samples = 0, deadline_ms = 30000;
  int knots = 1;
  uint64_t seed = 1;
  int8_t propagation = hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED;
  double action_weight = 0.01, scale_sd = 0.5, offset_sd = 1.0;
  double scale_min = 0.0, scale_max = INFINITY;  // the trust region of s
};

void usage() {
  std::printf(
      "usage: hgp-plan --scenario FILE --lcm-url URL [options]\n"
      "  Cross-entropy search over the scenario's policy u_t = K_t x_t + k_t + e_t: candidates\n"
      "  K_t -> s K_t, k_t -> s k_t + d(t) (gain scale s about the set point, offset trajectory d\n"
      "  piecewise linear between --knots values per action), each population scored by one\n"
      "  batch cost request to the hgpd at URL (ttl=0), the hand-tuned s = 1, d = 0 in every batch.\n"
      "  --cost FILE          the cost: {\"kind\": \"quadratic\"|\"saturating\", \"x_target\": one row or\n"
      "                       horizon + 1 rows, \"x_weight\": n_x x n_x[, \"u_weight\": n_u x n_u]}\n"
      "                       (hgp-sim arm writes tip_cost.json); else quadratic toward --target:\n"
      "  --target X0,X1,..    state target, Q = I (default: the scenario's x0_mean)\n"
      "  --action-weight R    R = R I with --target (default 0.01)\n"
      "  --candidates N (64)  --elite E (8)  --iterations I (6)  --seed S (1)  --knots J (1)\n"
      "  --scale-sd X (0.5)   initial sd of s\n"
      "  --scale-range LO,HI  keep s in [LO, HI] (samples clipped): where the model has data;\n"
      "                       outside it the search finds the model's errors (default 0,inf)\n"
      "  --offset-sd X (1)    initial sd of d for action a: X times the largest |K_t[a][j]|, i.e. a\n"
      "                       set-point shift of about X in the state's units\n"
      "  --mc-samples S       per candidate during the search (0: hgpd's); a cheaper rung\n"
      "  --eval-mc-samples S  for the final scores of the hand-tuned and best policy (0: hgpd's)\n"
      "  --propagation P      unscented (default), centre or linearised: how hgpd propagates each\n"
      "                       mixture component through the GPs in every batch (the request's\n"
      "                       propagation; linearised is the cheapest)\n"
      "  --deadline-ms D (30000)\n"
      "  --policy-out FILE    write the best policy as a scenario file (hgp-sim --policy runs it)\n"
      "  --report FILE        JSON: the cost, and for the hand-tuned and the best policy theta,\n"
      "                       the expected cost per step and in total, the predicted mixture mean\n"
      "                       and variance per step (scripts/plot_plan.py reads it)\n");
}

bool parse_list(const std::string& v, std::vector<double>* out) {
  size_t at = 0;
  while (at <= v.size()) {
    const size_t comma = v.find(',', at);
    const std::string part = v.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    if (part.empty() || *end || !std::isfinite(x)) return false;
    out->push_back(x);
    if (comma == std::string::npos) return true;
    at = comma + 1;
  }
  return false;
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
    else if (a == "--cost") o->cost_file = v;
    else if (a == "--report") o->report = v;
    else if (a == "--propagation") {
      if (!hgpd::parse_propagation(v, &o->propagation)) {
        *error = "bad --propagation " + v + " (" + hgpd::propagation_names() + ")";
        return false;
      }
    }
    else if (a == "--target") {
      if (!parse_list(v, &o->target)) {
        *error = "bad --target " + v;
        return false;
      }
    } else if (a == "--scale-range") {
      std::vector<double> range;
      if (!parse_list(v, &range) || range.size() != 2 || !(range[0] >= 0) || !(range[0] < range[1]) ||
          !(range[0] <= 1.0 && range[1] >= 1.0)) {
        *error = "bad --scale-range " + v + " (LO,HI with 0 <= LO <= 1 <= HI, LO < HI)";
        return false;
      }
      o->scale_min = range[0];
      o->scale_max = range[1];
    } else if (a == "--action-weight" || a == "--scale-sd" || a == "--offset-sd") {
      const double x = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !std::isfinite(x) || x < 0 || (a != "--action-weight" && x == 0)) {
        *error = "bad " + a + " " + v;
        return false;
      }
      (a == "--action-weight" ? o->action_weight : a == "--scale-sd" ? o->scale_sd : o->offset_sd) = x;
    } else {
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 0 || n > 1000000) {
        *error = "bad value for " + a;
        return false;
      }
      if (a == "--candidates") o->candidates = int(n);
      else if (a == "--elite") o->elite = int(n);
      else if (a == "--iterations") o->iterations = int(n);
      else if (a == "--mc-samples") o->mc_samples = int(n);
      else if (a == "--eval-mc-samples") o->eval_mc_samples = int(n);
      else if (a == "--deadline-ms") o->deadline_ms = int(n);
      else if (a == "--seed") o->seed = uint64_t(n);
      else if (a == "--knots") o->knots = int(n);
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
  if (o->candidates < 2 || o->candidates > hgpd::kMaxCandidates || o->elite < 1 || o->elite >= o->candidates) {
    *error = "--candidates must be 2..64 and --elite 1..candidates-1";
    return false;
  }
  if (o->iterations < 1 || o->knots < 1 || o->knots > 64) {
    *error = "--iterations must be >= 1 and --knots 1..64";
    return false;
  }
  if (!o->cost_file.empty() && !o->target.empty()) {
    *error = "--cost and --target exclude each other";
    return false;
  }
  return true;
}

// One batch request for `thetas`: the shared fields from the scenario, the candidates' policies.
hgp::rollout_batch_request_t batch_request(const hgpd::PolicyFamily& family, const hgpd::PlanCost& cost,
                                           const std::vector<std::vector<double>>& thetas, int mc_samples,
                                           int8_t propagation, int deadline_ms, int64_t seed, int8_t reply_mode) {
  const hgp::Scenario& s = family.base();
  // Entry t is used at step t < horizon: a scenario's horizon + 1 entries are sent as horizon.
  const int n = s.n_x, m = s.n_u, steps = s.policy_steps == 1 ? 1 : s.horizon;
  const int gain_steps = family.gain_steps() == 1 ? 1 : steps;
  hgp::rollout_batch_request_t b;
  b.version = 2;
  b.n_x = n;
  b.n_u = m;
  b.horizon = s.horizon;
  b.x0_mean = s.x0_mean;
  b.x0_cov.assign(size_t(n), std::vector<double>(size_t(n)));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) b.x0_cov[size_t(i)][size_t(j)] = s.x0_cov[size_t(i * n + j)];
  b.initial_mode = -2;  // hgpd takes it from the guard: the planner has no model
  b.n_candidates = int32_t(thetas.size());
  b.policy_steps = steps;
  b.gain_steps = gain_steps;
  for (const auto& theta : thetas) {
    const std::vector<double> K = family.gains(theta), k = family.offsets(theta);
    std::vector<std::vector<std::vector<double>>> Kc{size_t(gain_steps), std::vector<std::vector<double>>(size_t(m))};
    for (int t = 0; t < gain_steps; ++t)
      for (int a = 0; a < m; ++a)
        Kc[size_t(t)][size_t(a)].assign(K.begin() + long((t * m + a) * n), K.begin() + long((t * m + a + 1) * n));
    b.K.push_back(std::move(Kc));
    std::vector<std::vector<double>> kc{size_t(steps), std::vector<double>()};
    for (int t = 0; t < steps; ++t) kc[size_t(t)].assign(k.begin() + long(t * m), k.begin() + long((t + 1) * m));
    b.k.push_back(std::move(kc));
  }
  b.S.assign(size_t(steps), std::vector<std::vector<double>>(size_t(m), std::vector<double>(size_t(m))));
  for (int t = 0; t < steps; ++t)
    for (int a = 0; a < m; ++a)
      for (int j = 0; j < m; ++j) b.S[size_t(t)][size_t(a)][size_t(j)] = s.S[size_t((t * m + a) * m + j)];
  b.n_u_bounds = s.u_min.empty() ? 0 : m;
  b.u_min = s.u_min;
  b.u_max = s.u_max;
  if (b.n_u_bounds && s.u_max.empty()) b.u_max.assign(size_t(m), INFINITY);
  if (b.n_u_bounds == 0 && !s.u_max.empty()) {
    b.n_u_bounds = m;
    b.u_min.assign(size_t(m), -INFINITY);
  }
  b.mc_samples = mc_samples;
  b.max_components = 0;
  b.deadline_us = deadline_ms * 1000;
  b.seed = seed;
  b.ut_alpha = b.ut_beta = b.ut_kappa = 0;
  b.propagation = propagation;
  b.exact = 0;
  b.reply_mode = reply_mode;
  b.cost_per_step = reply_mode == hgp::rollout_batch_request_t::REPLY_COST ? 1 : 0;
  hgpd::set_request_cost(cost, &b);
  return b;
}

bool ask(hgpd::BatchClient* client, hgp::rollout_batch_request_t* b, int deadline_ms, hgpd::BatchResponse* reply,
         std::string* error) {
  int64_t id = 0;
  if (!client->send(b, &id, nullptr, error) || !client->wait(id, deadline_ms + 10000, reply, nullptr, error))
    return false;
  if (reply->n_candidates != b->n_candidates) {
    *error = "hgpd answered " + std::to_string(reply->n_candidates) + " of " + std::to_string(b->n_candidates) +
             " candidates: " + reply->message;
    return false;
  }
  return true;
}

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "hgp-plan: %s\n", message.c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  PlanOptions o;
  std::string error;
  if (!parse(argc, argv, &o, &error)) return fail(error, 2);
  hgp::Scenario scenario;
  if (!hgp::read_scenario(o.scenario, &scenario, &error)) return fail(error, 2);
  const int n = scenario.n_x, m = scenario.n_u;
  hgpd::PlanCost cost;
  if (!o.cost_file.empty()) {
    if (!hgpd::read_plan_cost(o.cost_file, n, m, scenario.horizon, &cost, &error)) return fail(error, 2);
  } else {
    if (o.target.empty()) o.target = scenario.x0_mean;
    if (int(o.target.size()) != n)
      return fail("--target has " + std::to_string(o.target.size()) + " values, the scenario's state " +
                      std::to_string(n),
                  2);
    cost = hgpd::target_plan_cost(o.target, m, o.action_weight);
  }
  // Before the search: a path that cannot be written fails now, not after minutes.
  for (const std::string* path : {&o.policy_out, &o.report}) {
    if (path->empty()) continue;
    if (!hgp::check_output_path(*path, &error)) return fail(error, 2);
    const std::filesystem::path dir = std::filesystem::path(*path).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir)) return fail(*path + ": no directory " + dir.string(), 2);
  }
  hgpd::BatchClient client;
  if (!client.open(o.lcm_url, &error)) return fail(error, 1);

  if (o.knots > 1 && scenario.policy_steps == 1) {
    // An offset trajectory needs an entry per step: the time-invariant policy repeated.
    const int steps = scenario.horizon + 1;
    hgp::Scenario per_step = scenario;
    per_step.policy_steps = steps;
    per_step.K.clear();
    per_step.k.clear();
    per_step.S.clear();
    for (int t = 0; t < steps; ++t) {
      per_step.K.insert(per_step.K.end(), scenario.K.begin(), scenario.K.end());
      per_step.k.insert(per_step.k.end(), scenario.k.begin(), scenario.k.end());
      per_step.S.insert(per_step.S.end(), scenario.S.begin(), scenario.S.end());
    }
    scenario = std::move(per_step);
  }
  const hgpd::PolicyFamily family(scenario, o.knots);
  std::vector<double> sd(size_t(family.dims()));
  sd[0] = o.scale_sd;
  for (int a = 0; a < m; ++a) {
    double gain = 0;
    for (size_t i = 0; i < scenario.K.size(); ++i)
      if (int(i / size_t(n)) % m == a) gain = std::max(gain, std::fabs(scenario.K[i]));
    for (int j = 0; j < o.knots; ++j) sd[size_t(1 + j * m + a)] = std::max(1e-6, o.offset_sd * gain);
  }
  hgpd::CrossEntropySearch search(family.identity(), sd, o.seed);
  const auto kCost = hgp::rollout_batch_request_t::REPLY_COST;
  std::vector<double> best = family.identity();
  double best_cost = INFINITY;
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<std::vector<double>> population{family.identity()};  // 0: hand-tuned
    while (int(population.size()) < o.candidates) {
      population.push_back(search.sample());
      population.back()[0] = std::clamp(population.back()[0], o.scale_min, o.scale_max);
    }
    hgp::rollout_batch_request_t b = batch_request(family, cost, population, o.mc_samples, o.propagation,
                                                   o.deadline_ms, int64_t(o.seed * 1000 + uint64_t(it)), kCost);
    hgpd::BatchResponse reply;
    if (!ask(&client, &b, o.deadline_ms, &reply, &error)) return fail(error, 1);
    const std::vector<int> order = hgpd::cost_order(reply.cost_mean);
    const int top = order[0];
    if (reply.cost_mean[size_t(top)] < best_cost) {
      best_cost = reply.cost_mean[size_t(top)];
      best = population[size_t(top)];
    }
    search.refit(population, reply.cost_mean, o.elite, 0.01);
    std::printf("iteration %d: best expected cost %.4g (scale %.3f), hand-tuned %.4g; hgpd %lld ms at %d samples / "
                "%d components / %s propagation\n",
                it + 1, reply.cost_mean[size_t(top)], population[size_t(top)][0], reply.cost_mean[0],
                static_cast<long long>(reply.compute_us / 1000), reply.mc_samples, reply.max_components,
                hgpd::propagation_name(reply.variance_at_centre));
    std::fflush(stdout);
  }

  // The final scores: hand-tuned and best in one batch (one seed), per step, and their moments.
  const std::vector<std::vector<double>> finalists{family.identity(), best};
  const int64_t eval_seed = int64_t(o.seed * 1000 + 999);
  hgp::rollout_batch_request_t b =
      batch_request(family, cost, finalists, o.eval_mc_samples, o.propagation, o.deadline_ms, eval_seed, kCost);
  hgpd::BatchResponse costs, moments;
  if (!ask(&client, &b, o.deadline_ms, &costs, &error)) return fail(error, 1);
  b = batch_request(family, cost, finalists, o.eval_mc_samples, o.propagation, o.deadline_ms, eval_seed,
                    hgp::rollout_batch_request_t::REPLY_MOMENTS);
  if (!ask(&client, &b, o.deadline_ms, &moments, &error)) return fail(error, 1);

  std::printf("best: scale %.4f, offsets (knot x action):", best[0]);
  for (size_t j = 1; j < best.size(); ++j) std::printf(" %.4g", best[j]);
  std::printf("\nexpected cost at %d samples: best %.4g (sd bound %.4g), hand-tuned %.4g (%.4g), one batch\n",
              costs.mc_samples, costs.cost_mean[1], costs.cost_sd[1], costs.cost_mean[0], costs.cost_sd[0]);

  if (!o.policy_out.empty() && !hgp::write_scenario(o.policy_out, family.scenario(best), &error))
    return fail(error, 1);
  if (!o.report.empty()) {
    nlohmann::json report;
    report["scenario"] = o.scenario;
    report["cost"] = hgpd::plan_cost_json(cost);
    report["mc_samples"] = costs.mc_samples;
    report["max_components"] = costs.max_components;
    report["propagation"] = hgpd::propagation_name(costs.variance_at_centre);
    const char* names[] = {"hand-tuned", "planned"};
    const size_t steps = size_t(moments.n_steps), nx = size_t(moments.n_x);
    for (size_t c = 0; c < 2; ++c) {
      nlohmann::json p;
      p["name"] = names[c];
      p["theta"] = finalists[c];
      p["cost_mean"] = costs.cost_mean[c];
      p["cost_sd"] = costs.cost_sd[c];
      const size_t cs = size_t(costs.n_cost_steps);
      p["step_cost_mean"] = std::vector<double>(costs.step_cost_mean.begin() + long(c * cs),
                                                costs.step_cost_mean.begin() + long((c + 1) * cs));
      nlohmann::json mean = nlohmann::json::array(), var = nlohmann::json::array();
      for (size_t t = 0; t < steps; ++t) {
        const double* mu = moments.mean.data() + (c * steps + t) * nx;
        const double* cov = moments.cov.data() + (c * steps + t) * nx * nx;
        std::vector<double> v(nx);
        for (size_t i = 0; i < nx; ++i) v[i] = cov[i * nx + i];
        mean.push_back(std::vector<double>(mu, mu + nx));
        var.push_back(v);
      }
      p["mean"] = mean;
      p["var"] = var;
      report["policies"].push_back(p);
    }
    if (!hgp::write_output_file(o.report, report.dump() + "\n", &error)) return fail(error, 1);
  }
  return 0;
}
