// Batches of candidate policies (hgp_rollout_batch): each candidate's result is the single
// rollout's bit for bit; moments and costs agree with the mixture they summarise; common
// random numbers shrink the variance of cost differences; bad requests are refused.
// Also initial_mode -2 (the guard's mode at the initial mean) and exact requests.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "expected_cost.hpp"
#include "hgp/hgp.h"
#include "synthetic_model.hpp"
#include "test_support.hpp"

namespace {

// A candidate: the runner's policy with the gain scaled and the offset shifted.
struct Candidate {
  Candidate(const hgp_test::RolloutRunner& r, double gain, double offset)
      : K(r.K), k(r.k), S(r.S) {
    for (double& v : K) v *= gain;
    for (double& v : k) v += offset;
    policy.n_steps = 1;
    policy.K = K.data();
    policy.k = k.data();
    policy.S = S.data();
  }
  std::vector<double> K, k, S;
  hgp_policy policy{};
};

std::vector<double> result_values(const hgp_rollout_result& res, int n_x) {
  std::vector<double> out;
  for (int t = 0; t < res.steps_written; ++t) {
    out.push_back(res.n_components[t]);
    for (int c = 0; c < res.n_components[t]; ++c) {
      const size_t i = size_t(t) * res.capacity_segments + c;
      out.push_back(res.mode[i]);
      out.push_back(res.weight[i]);
      for (int a = 0; a < n_x; ++a) out.push_back(res.mean[i * n_x + a]);
      for (int a = 0; a < n_x * n_x; ++a) out.push_back(res.cov[i * n_x * n_x + a]);
    }
  }
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Outputs for `count` candidates.
struct BatchOutputs {
  BatchOutputs(int count, int n_x, int n_modes, hgp_limits limits)
      : results(size_t(count)), moments(size_t(count)), costs(size_t(count)), stats(size_t(count)) {
    const size_t rb = hgp_result_size(n_x, limits.max_horizon, limits.max_segments) / 8 + 1;
    const size_t mb = hgp_moments_size(n_x, n_modes, limits.max_horizon) / 8 + 1;
    const size_t cb = hgp_cost_summary_size(limits.max_horizon) / 8 + 1;
    memory.resize(size_t(count) * (rb + mb + cb));
    double* p = memory.data();
    for (int c = 0; c < count; ++c) {
      REQUIRE(hgp_result_bind(&results[size_t(c)], n_x, limits.max_horizon, limits.max_segments, p, rb * 8) == HGP_OK);
      p += rb;
      REQUIRE(hgp_moments_bind(&moments[size_t(c)], n_x, n_modes, limits.max_horizon, p, mb * 8) == HGP_OK);
      p += mb;
      REQUIRE(hgp_cost_summary_bind(&costs[size_t(c)], limits.max_horizon, p, cb * 8) == HGP_OK);
      p += cb;
    }
  }
  std::vector<double> memory;
  std::vector<hgp_rollout_result> results;
  std::vector<hgp_moments> moments;
  std::vector<hgp_cost_summary> costs;
  std::vector<hgp_batch_stats> stats;
};

struct Fixture {
  Fixture() : loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3)), runner(loaded.model, hgp_limits{30, 4, 64}) {
    REQUIRE(loaded.status == HGP_OK);
    REQUIRE(runner.create_status == HGP_OK);
    hgp_test::use_stable_diagonal_policy(runner);
    runner.request.x0_mean = runner.x0_mean.data();
    runner.request.x0_cov = runner.x0_cov.data();
    x_target.assign(6, 0.4);
    q.assign(36, 0.0);
    r.assign(9, 0.0);
    for (int i = 0; i < 6; ++i) q[size_t(i) * 7] = 1.0 + 0.1 * i;
    for (int i = 0; i < 3; ++i) r[size_t(i) * 4] = 0.5;
    cost.kind = HGP_COST_QUADRATIC;
    cost.n_targets = 1;
    cost.x_target = x_target.data();
    cost.x_weight = q.data();
    cost.u_weight = r.data();
  }
  hgp_test::LoadedModel loaded;
  hgp_test::RolloutRunner runner;
  std::vector<double> x_target, q, r;
  hgp_cost cost{};
};

// E c and E c^2 of a joint Gaussian (x, u) with u = K x + k + e, e ~ N(0, S), from x's
// (row-major) mean and covariance: the exact joint the unclipped policy gives.
void joint_cost(const Fixture& f, const Candidate& cand, const double* mean, const double* cov, bool action,
                double* first, double* second) {
  const int n = 6, nu = 3, d = 9;
  std::vector<double> zm(d), zc(size_t(d) * d, 0.0), w(size_t(d) * d, 0.0), target(d, 0.0),
      scratch(hgp::expected_cost_scratch(d));
  for (int i = 0; i < n; ++i) {
    zm[size_t(i)] = mean[i];
    target[size_t(i)] = f.x_target[size_t(i)];
    for (int j = 0; j < n; ++j) {
      zc[size_t(i) * d + j] = cov[i * n + j];
      w[size_t(i) * d + j] = f.q[size_t(i) * n + j];
    }
  }
  if (!action) {
    hgp::quadratic_cost_moments(n, mean, cov, f.x_target.data(), f.q.data(), scratch.data(), first, second);
    return;
  }
  for (int a = 0; a < nu; ++a) {
    double m = cand.k[size_t(a)];
    for (int j = 0; j < n; ++j) m += cand.K[size_t(a) * n + j] * mean[j];
    zm[size_t(n + a)] = m;
    for (int j = 0; j < n; ++j) {  // K P
      double s = 0;
      for (int i = 0; i < n; ++i) s += cand.K[size_t(a) * n + i] * cov[i * n + j];
      zc[size_t(n + a) * d + j] = zc[size_t(j) * d + n + a] = s;
    }
    for (int b = 0; b < nu; ++b) {  // K P K' + S
      double s = cand.S[size_t(a) * nu + b];
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) s += cand.K[size_t(a) * n + i] * cov[i * n + j] * cand.K[size_t(b) * n + j];
      zc[size_t(n + a) * d + n + b] = s;
    }
    for (int b = 0; b < nu; ++b) w[size_t(n + a) * d + n + b] = f.r[size_t(a) * nu + b];
  }
  hgp::quadratic_cost_moments(d, zm.data(), zc.data(), target.data(), w.data(), scratch.data(), first, second);
}

// The runner's request as a batch of one (exact or not), into the runner's result; the
// batch's stats into *stats and the rollout's into r.stats.
hgp_status run_batch_of_one(hgp_test::RolloutRunner& r, int exact, hgp_batch_stats* stats) {
  r.request.x0_mean = r.x0_mean.data();
  r.request.x0_cov = r.x0_cov.data();
  r.request.policy.n_steps = int32_t(r.K.size() / (size_t(r.n_u) * r.n_x));
  r.request.policy.K = r.K.data();
  r.request.policy.k = r.k.data();
  r.request.policy.S = r.S.data();
  hgp_batch_request b{};
  b.base = r.request;
  b.n_candidates = 1;
  b.policies = &r.request.policy;
  b.exact = exact;
  const hgp_status status = hgp_rollout_batch(r.model, r.workspace, &b, &r.result, nullptr, nullptr, stats);
  r.stats = stats->rollout;
  return status;
}

}  // namespace

TEST_CASE("a batch gives each candidate the single rollout's result, bit for bit", "[lib][batch]") {
  Fixture f;
  const Candidate cands[3] = {Candidate(f.runner, 1.0, 0.0), Candidate(f.runner, 0.5, 0.1),
                              Candidate(f.runner, 1.5, -0.1)};
  hgp_policy policies[3] = {cands[0].policy, cands[1].policy, cands[2].policy};
  hgp_batch_request batch{};
  batch.base = f.runner.request;
  batch.n_candidates = 3;
  batch.policies = policies;
  batch.cost = &f.cost;
  BatchOutputs out(3, 6, 4, f.runner.limits);
  REQUIRE(hgp_rollout_batch(f.loaded.model, f.runner.workspace, &batch, out.results.data(), out.moments.data(),
                            out.costs.data(), out.stats.data()) == HGP_OK);
  for (int c = 0; c < 3; ++c) {
    INFO("candidate " << c);
    hgp_rollout_request one = f.runner.request;
    one.policy = policies[c];
    REQUIRE(hgp_rollout(f.loaded.model, f.runner.workspace, &one, &f.runner.result, &f.runner.stats) == HGP_OK);
    CHECK(same_bits(result_values(out.results[size_t(c)], 6), result_values(f.runner.result, 6)));
    CHECK(out.stats[size_t(c)].rollout.guard_samples == f.runner.stats.guard_samples);

    // Moments: the mixture's mean, covariance and mode probabilities.
    const hgp_rollout_result& res = out.results[size_t(c)];
    const hgp_moments& m = out.moments[size_t(c)];
    REQUIRE(m.steps_written == 31);
    for (int t = 0; t <= 30; t += 6) {
      std::vector<double> mean(6, 0.0), prob(4, 0.0);
      for (int s = 0; s < res.n_components[t]; ++s) {
        const size_t i = size_t(t) * res.capacity_segments + s;
        prob[size_t(res.mode[i])] += res.weight[i];
        for (int a = 0; a < 6; ++a) mean[size_t(a)] += res.weight[i] * res.mean[i * 6 + a];
      }
      for (int a = 0; a < 6; ++a) CHECK(m.mean[size_t(t) * 6 + a] == Approx(mean[size_t(a)]).margin(1e-12));
      for (int j = 0; j < 4; ++j) CHECK(m.mode_prob[size_t(t) * 4 + j] == Approx(prob[size_t(j)]).margin(1e-15));
      // cov = sum w (P + mu mu') - m m'
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          double v = -mean[size_t(a)] * mean[size_t(b)];
          for (int s = 0; s < res.n_components[t]; ++s) {
            const size_t i = size_t(t) * res.capacity_segments + s;
            v += res.weight[i] * (res.cov[i * 36 + size_t(a) * 6 + b] + res.mean[i * 6 + a] * res.mean[i * 6 + b]);
          }
          CHECK(m.cov[size_t(t) * 36 + size_t(a) * 6 + b] == Approx(v).margin(1e-12));
        }
    }

    // Costs: per step the closed form over the step's components, the action term from the
    // joint with the (unclipped) policy; the last step without an action.
    const hgp_cost_summary& cs = out.costs[size_t(c)];
    REQUIRE(cs.steps_written == 31);
    double total = 0, total_sd = 0;
    for (int t = 0; t <= 30; ++t) {
      double first = 0, second = 0;
      for (int s = 0; s < res.n_components[t]; ++s) {
        const size_t i = size_t(t) * res.capacity_segments + s;
        double f1 = 0, f2 = 0;
        joint_cost(f, cands[c], res.mean + i * 6, res.cov + i * 36, t < 30, &f1, &f2);
        first += res.weight[i] * f1;
        second += res.weight[i] * f2;
      }
      CHECK(cs.step_mean[t] == Approx(first).epsilon(1e-9));
      CHECK(cs.step_sd[t] == Approx(std::sqrt(std::fmax(0.0, second - first * first))).epsilon(1e-6));
      total += cs.step_mean[t];
      total_sd += cs.step_sd[t];
    }
    CHECK(cs.total_mean == Approx(total).epsilon(1e-12));
    CHECK(cs.total_sd == Approx(total_sd).epsilon(1e-12));
  }
  // Different candidates, different costs (the test would pass vacuously otherwise).
  CHECK(out.costs[0].total_mean != out.costs[1].total_mean);
}

TEST_CASE("common random numbers shrink the variance of cost differences", "[lib][batch]") {
  Fixture f;
  f.cost.kind = HGP_COST_SATURATING;
  f.cost.u_weight = nullptr;
  for (double& v : f.q) v *= 0.5;
  f.runner.request.horizon = 20;
  f.runner.request.mc_samples = 16;  // few samples: much Monte Carlo noise to cancel
  const Candidate a(f.runner, 1.0, 0.0), b(f.runner, 1.1, 0.02);
  hgp_policy pair[2] = {a.policy, b.policy};
  BatchOutputs out(2, 6, 4, f.runner.limits);
  hgp_batch_request batch{};
  batch.base = f.runner.request;
  batch.n_candidates = 2;
  batch.policies = pair;
  batch.cost = &f.cost;
  hgp_batch_request single = batch;
  single.n_candidates = 1;
  const int seeds = 40;
  std::vector<double> crn, independent;
  for (int s = 0; s < seeds; ++s) {
    batch.base.seed = uint64_t(100 + s);
    REQUIRE(hgp_rollout_batch(f.loaded.model, f.runner.workspace, &batch, nullptr, nullptr, out.costs.data(),
                              nullptr) == HGP_OK);
    const double a_cost = out.costs[0].total_mean;
    crn.push_back(out.costs[1].total_mean - a_cost);
    // Candidate b alone under another seed: independent random numbers.
    single.policies = pair + 1;
    single.base.seed = uint64_t(100000 + s);
    REQUIRE(hgp_rollout_batch(f.loaded.model, f.runner.workspace, &single, nullptr, nullptr, out.costs.data() + 1,
                              nullptr) == HGP_OK);
    independent.push_back(out.costs[1].total_mean - a_cost);
  }
  auto variance = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= double(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return s / double(v.size() - 1);
  };
  const double v_crn = variance(crn), v_ind = variance(independent);
  INFO("variance of the difference: common " << v_crn << ", independent " << v_ind);
  REQUIRE(v_ind > 0);
  CHECK(v_crn < 0.25 * v_ind);
}

TEST_CASE("a batch refuses bad requests with a status, not a crash", "[lib][batch]") {
  Fixture f;
  const Candidate a(f.runner, 1.0, 0.0);
  hgp_batch_request batch{};
  batch.base = f.runner.request;
  batch.n_candidates = 1;
  batch.policies = &a.policy;
  batch.cost = &f.cost;
  BatchOutputs out(1, 6, 4, f.runner.limits);
  auto run = [&]() {
    return hgp_rollout_batch(f.loaded.model, f.runner.workspace, &batch, nullptr, nullptr, out.costs.data(), nullptr);
  };
  REQUIRE(run() == HGP_OK);
  batch.n_candidates = 0;
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  const hgp_policy two[2] = {a.policy, a.policy};
  batch.policies = two;
  batch.n_candidates = 2;
  batch.base.pace_min_mc_samples = 8;  // pacing would part the candidates' rungs
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  batch.n_candidates = 1;
  CHECK(run() == HGP_OK);  // one candidate may pace
  batch.base.pace_min_mc_samples = 0;
  batch.exact = 3;
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  batch.exact = 0;
  batch.cost = nullptr;
  CHECK(run() == HGP_ERR_NULL_ARGUMENT);
  batch.cost = &f.cost;
  f.cost.kind = 7;
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.cost.kind = HGP_COST_SATURATING;  // with an action weight
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.cost.kind = HGP_COST_QUADRATIC;
  f.x_target[2] = std::nan("");
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.x_target[2] = 0;
  f.q[1] = 5;  // not symmetric
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.q[1] = 0;
  f.q[0] = -1;  // not PSD
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.q[0] = 1;
  f.cost.n_targets = 5;  // neither 1 nor horizon + 1
  CHECK(run() == HGP_ERR_BAD_REQUEST);
  f.cost.n_targets = 1;
  out.costs[0].capacity_steps = 3;
  CHECK(run() == HGP_ERR_OVER_LIMIT);
  CHECK(hgp_rollout_batch(f.loaded.model, f.runner.workspace, nullptr, nullptr, nullptr, nullptr, nullptr) ==
        HGP_ERR_NULL_ARGUMENT);
}

TEST_CASE("per-step targets: entry t is step t's target", "[lib][batch]") {
  Fixture f;
  f.cost.u_weight = nullptr;
  const Candidate a(f.runner, 1.0, 0.0);
  hgp_batch_request batch{};
  batch.base = f.runner.request;
  batch.n_candidates = 1;
  batch.policies = &a.policy;
  batch.cost = &f.cost;
  BatchOutputs out(1, 6, 4, f.runner.limits);
  REQUIRE(hgp_rollout_batch(f.loaded.model, f.runner.workspace, &batch, out.results.data(), nullptr,
                            out.costs.data(), nullptr) == HGP_OK);
  const std::vector<double> constant(out.costs[0].step_mean, out.costs[0].step_mean + 31);
  // The same target repeated per step gives the same costs; moving step 7's changes step 7 only.
  std::vector<double> targets;
  for (int t = 0; t <= 30; ++t) targets.insert(targets.end(), f.x_target.begin(), f.x_target.end());
  for (int i = 0; i < 6; ++i) targets[7 * 6 + size_t(i)] = -1.0;
  f.cost.n_targets = 31;
  f.cost.x_target = targets.data();
  REQUIRE(hgp_rollout_batch(f.loaded.model, f.runner.workspace, &batch, nullptr, nullptr, out.costs.data(),
                            nullptr) == HGP_OK);
  for (int t = 0; t <= 30; ++t) {
    INFO("step " << t);
    if (t == 7)
      CHECK(out.costs[0].step_mean[t] != constant[size_t(t)]);
    else
      CHECK(out.costs[0].step_mean[t] == constant[size_t(t)]);
  }
}

TEST_CASE("initial_mode -2 takes the guard's mode at the initial mean and first action", "[lib][rollout]") {
  Fixture f;
  hgp_test::RolloutRunner& r = f.runner;
  for (int trial = 0; trial < 6; ++trial) {
    for (int i = 0; i < 6; ++i) r.x0_mean[size_t(i)] = 0.6 * std::sin(1.7 * trial + i);
    std::vector<double> xu(9);
    for (int i = 0; i < 6; ++i) xu[size_t(i)] = r.x0_mean[size_t(i)];
    for (int a = 0; a < 3; ++a) {
      double u = r.k[size_t(a)];
      for (int j = 0; j < 6; ++j) u += r.K[size_t(a) * 6 + j] * r.x0_mean[size_t(j)];
      xu[size_t(6 + a)] = u;
    }
    int32_t guard_mode = -1;
    REQUIRE(hgp_guard_predict(f.loaded.model, r.workspace, xu.data(), &guard_mode, nullptr) == HGP_OK);
    r.request.initial_mode = guard_mode;
    REQUIRE(r.run() == HGP_OK);
    const std::vector<double> explicit_mode = result_values(r.result, 6);
    r.request.initial_mode = -2;
    REQUIRE(r.run() == HGP_OK);
    CHECK(r.result.mode[0] == guard_mode);
    CHECK(same_bits(result_values(r.result, 6), explicit_mode));
    hgp_batch_stats stats{};
    REQUIRE(run_batch_of_one(r, 0, &stats) == HGP_OK);
    CHECK(stats.initial_mode_used == guard_mode);
    CHECK(r.result.mode[0] == guard_mode);
    CHECK(same_bits(result_values(r.result, 6), explicit_mode));
  }
  r.request.initial_mode = -3;
  CHECK(r.run() == HGP_ERR_BAD_REQUEST);
}

TEST_CASE("exact requests are never paced: bit-identical under load", "[lib][rollout][exact]") {
  Fixture f;
  hgp_test::RolloutRunner& r = f.runner;
  REQUIRE(r.run() == HGP_OK);
  const std::vector<double> quiet = result_values(r.result, 6);
  const double full_s = r.stats.elapsed_seconds;

  // Two threads busy with rollouts of their own on the same model (2 cores here).
  std::atomic<bool> stop{false};
  std::vector<std::thread> load;
  for (int i = 0; i < 2; ++i)
    load.emplace_back([&, i]() {
      hgp_test::RolloutRunner other(f.loaded.model, hgp_limits{30, 4, 64});
      hgp_test::use_stable_diagonal_policy(other);
      other.request.seed = uint64_t(77 + i);
      while (!stop.load()) other.run();
    });
  int paced_plain = 0;
  for (int rep = 0; rep < 5; ++rep) {
    // Asked to pace against a deadline a quarter of the quiet time away: an exact request
    // ignores that and keeps the requested rung; it may stop at the deadline, never degrade.
    hgp_batch_stats stats{};
    r.request.pace_min_mc_samples = 8;
    r.request.deadline_ns = hgp::monotonic_ns() + int64_t(0.25 * full_s * 1e9);
    const hgp_status status = run_batch_of_one(r, 1, &stats);
    CHECK((status == HGP_OK || status == HGP_ERR_DEADLINE));
    CHECK(r.stats.paced_at_step == 0);
    CHECK(r.stats.mc_samples == 64);
    CHECK(r.stats.variance_at_centre_used == 0);
    const std::vector<double> got = result_values(r.result, 6);
    REQUIRE(got.size() <= quiet.size());
    CHECK(std::memcmp(got.data(), quiet.data(), got.size() * sizeof(double)) == 0);
    // Without a deadline, under the same load: the whole result, bit for bit.
    r.request.deadline_ns = 0;
    REQUIRE(run_batch_of_one(r, 1, &stats) == HGP_OK);
    CHECK(same_bits(result_values(r.result, 6), quiet));
    // The same request without the flag may pace (not asserted: it depends on timing).
    r.request.deadline_ns = hgp::monotonic_ns() + int64_t(0.25 * full_s * 1e9);
    run_batch_of_one(r, 0, &stats);
    paced_plain += r.stats.paced_at_step > 0;
    r.request.deadline_ns = 0;
    r.request.pace_min_mc_samples = 0;
  }
  stop = true;
  for (std::thread& t : load) t.join();
  INFO("plain requests paced: " << paced_plain << " of 5");
  hgp_batch_stats stats{};
  CHECK(run_batch_of_one(r, 2, &stats) == HGP_ERR_BAD_REQUEST);
}

TEST_CASE("stats count the work as it ran (components per step, centre-variance steps and samples)", "[lib][rollout]") {
  Fixture f;
  hgp_test::RolloutRunner& r = f.runner;
  for (int centre = 0; centre <= 1; ++centre) {
    r.request.variance_at_centre = centre;
    hgp_batch_stats stats{};
    REQUIRE(run_batch_of_one(r, 0, &stats) == HGP_OK);
    int64_t components = 0;
    for (int t = 0; t < r.request.horizon; ++t) components += r.result.n_components[t];
    CHECK(stats.segment_steps == components);
    CHECK(stats.centre_segment_steps == (centre ? components : 0));
    CHECK(stats.rollout.guard_samples == components * 64);
    CHECK(components > r.request.horizon);  // the mixture split: more than one component somewhere
  }
}
