// Proof that a rollout allocates nothing once its workspace exists: the tests' allocation
// counter (operator new always; the malloc family outside sanitizer builds), on every thread,
// plus EIGEN_RUNTIME_NO_MALLOC with Eigen::internal::set_is_malloc_allowed(false)
// around 100 rollouts, guard and GP evaluations.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <memory>

#include <Eigen/Core>

#include "allocation_counter.hpp"
#include "hgp/hgp.h"
#include "synthetic_model.hpp"
#include "test_support.hpp"

namespace {

// More paced rollouts (deadline now + tight_ns) until one changes rungs, at most `tries`: on a
// loaded machine a paced rollout can be preempted past its deadline before the pacer has
// measured a step, or its deadline can prove generous. Every one must end OK or with
// HGP_ERR_DEADLINE (counted in *failed otherwise).
bool paced_within(hgp_test::RolloutRunner& r, int64_t tight_ns, int tries, int* failed) {
  for (int i = 0; i < tries; ++i) {
    r.request.seed = uint64_t(1000 + i);
    r.request.pace_min_mc_samples = 8;
    r.request.deadline_ns = hgp::monotonic_ns() + tight_ns;
    const hgp_status status = r.run();
    *failed += status != HGP_OK && status != HGP_ERR_DEADLINE;
    if (r.stats.paced_at_step > 0) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("100 rollouts after workspace creation allocate nothing", "[lib][rollout][alloc]") {
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3));
  REQUIRE(loaded.status == HGP_OK);
  hgp_test::RolloutRunner r(loaded.model, hgp_limits{15, 3, 48});
  REQUIRE(r.create_status == HGP_OK);
  r.x0_cov.assign(36, 0.0);
  for (int i = 0; i < 6; ++i) r.x0_cov[i * 7] = 0.05;
  for (int i = 0; i < 3; ++i) {
    r.K[i * 6 + i] = -0.3;
    r.S[i * 4] = 1e-3;
  }
  const double lo[3] = {-0.2, -0.2, -0.2}, hi[3] = {0.2, 0.2, 0.2};
  // Warm-up (first-call statics in libm / Eigen), and the fastest of five full rollouts: a
  // slow one preempted on a loaded machine would make the deadline below generous.
  double fastest = 1e9;
  for (int i = 0; i < 5; ++i) {
    REQUIRE(r.run() == HGP_OK);
    fastest = std::min(fastest, r.stats.elapsed_seconds);
  }
  // A third of a full rollout's time: the paced ones below must change rungs (any build's speed).
  const int64_t tight_ns = int64_t(fastest / 3 * 1e9);
  std::vector<double> xu(9, 0.1), mean(6), var(6), decisions(6);
  int32_t mode = 0;

  long allocations = 0;
  auto counter = std::make_unique<hgp_test::CountAllocations>(hgp_test::CountAllocations::Scope::kAllThreads);
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0, multi_segment = 0, paced_runs = 0;
  for (int i = 0; i < 100; ++i) {
    r.request.seed = uint64_t(i);
    r.request.initial_mode = i % 2 == 0 ? -1 : 1;
    r.request.policy.u_min = i % 3 == 0 ? lo : nullptr;
    r.request.policy.u_max = i % 3 == 0 ? hi : nullptr;
    r.request.variance_at_centre = i % 7 == 3 ? HGP_PROPAGATE_LINEARISED : HGP_PROPAGATE_UNSCENTED;
    // Every fifth rollout paced against a deadline it cannot meet at full size.
    const bool paced = i % 5 == 4;
    r.request.pace_min_mc_samples = paced ? 8 : 0;
    r.request.deadline_ns = paced ? hgp::monotonic_ns() + tight_ns : 0;
    const hgp_status status = r.run();
    ok += status == HGP_OK || (paced && status == HGP_ERR_DEADLINE);
    paced_runs += r.stats.paced_at_step > 0;
    multi_segment += r.stats.segments_max > 1;
    hgp_guard_predict(loaded.model, r.workspace, xu.data(), &mode, decisions.data());
    hgp_gp_predict(loaded.model, r.workspace, 0, -1, xu.data(), mean.data(), var.data());
  }
  int retry_failures = 0;
  if (paced_runs == 0) paced_runs = paced_within(r, tight_ns, 200, &retry_failures);
  Eigen::internal::set_is_malloc_allowed(true);
  allocations = counter->count();
  counter.reset();
  CHECK(ok == 100);
  CHECK(retry_failures == 0);
  CHECK(multi_segment > 0);  // the guard really split segments
  CHECK(paced_runs > 0);     // pacing really changed rungs inside the window
  CHECK(allocations == 0);
  // The counter works: an allocation inside the window is seen (the pointers escape into a
  // volatile, so the compiler cannot elide the pair).
  static void* volatile escaped = nullptr;
  {
    hgp_test::CountAllocations seen(hgp_test::CountAllocations::Scope::kAllThreads);
    escaped = new double(1);
    CHECK(seen.count() == 1);
  }
  delete static_cast<double*>(escaped);
  escaped = nullptr;
  if (hgp_test::counts_c_allocations()) {
    hgp_test::CountAllocations seen(hgp_test::CountAllocations::Scope::kAllThreads);
    escaped = std::malloc(16);
    CHECK(seen.count() == 1);
  }
  std::free(escaped);
}

TEST_CASE("budgeted rollouts (several components per mode) allocate nothing, paced or not",
          "[lib][rollout][budget][alloc]") {
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3));
  REQUIRE(loaded.status == HGP_OK);
  hgp_test::RolloutRunner r(loaded.model, hgp_limits{15, 8, 48});
  REQUIRE(r.create_status == HGP_OK);
  for (int i = 0; i < 6; ++i) r.x0_cov[i * 7] = 0.05;
  for (int i = 0; i < 3; ++i) {
    r.K[i * 6 + i] = -0.3;
    r.S[i * 4] = 1e-3;
  }
  r.request.component_budget = 8;
  double fastest = 1e9;
  for (int i = 0; i < 3; ++i) {
    REQUIRE(r.run() == HGP_OK);
    fastest = std::min(fastest, r.stats.elapsed_seconds);
  }
  const int64_t tight_ns = int64_t(fastest / 3 * 1e9);
  auto counter = std::make_unique<hgp_test::CountAllocations>(hgp_test::CountAllocations::Scope::kAllThreads);
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0, shared_mode = 0, paced_runs = 0;
  for (int i = 0; i < 30; ++i) {
    r.request.seed = uint64_t(i);
    r.request.initial_mode = i % 2 == 0 ? -1 : 1;
    r.request.component_budget = i % 3 == 0 ? 4 : 8;
    const bool paced = i % 5 == 4;  // down the ladder, through the budget's rung
    r.request.pace_min_mc_samples = paced ? 8 : 0;
    r.request.deadline_ns = paced ? hgp::monotonic_ns() + tight_ns : 0;
    const hgp_status status = r.run();
    ok += status == HGP_OK || (paced && status == HGP_ERR_DEADLINE);
    paced_runs += r.stats.paced_at_step > 0;
    // Some step holds two components of one mode: the budget was really used.
    for (int t = 0; t < r.result.steps_written; ++t)
      for (int c = 1; c < r.result.n_components[t]; ++c)
        if (r.mode(t, c) == r.mode(t, c - 1)) {
          ++shared_mode;
          t = r.result.steps_written;
          break;
        }
  }
  int retry_failures = 0;
  if (paced_runs == 0) paced_runs = paced_within(r, tight_ns, 200, &retry_failures);
  Eigen::internal::set_is_malloc_allowed(true);
  const long allocations = counter->count();
  counter.reset();
  CHECK(ok == 30);
  CHECK(retry_failures == 0);
  CHECK(shared_mode > 0);
  CHECK(paced_runs > 0);
  CHECK(allocations == 0);
}

TEST_CASE("an arm-size rollout allocates nothing either", "[lib][rollout][alloc]") {
  const hgp_test::SyntheticSizes sizes;  // n_x 14, n_u 7, 8 modes, 64 inducing, 400 SVs
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(sizes, 11));
  REQUIRE(loaded.status == HGP_OK);
  hgp_test::RolloutRunner r(loaded.model, hgp_limits{3, 4, 210});
  REQUIRE(r.create_status == HGP_OK);
  for (int i = 0; i < 14; ++i) r.x0_cov[i * 15] = 0.05;
  for (int i = 0; i < 7; ++i) r.S[i * 8] = 1e-4;
  REQUIRE(r.run() == HGP_OK);
  long allocations = 0;
  {
    hgp_test::CountAllocations counter(hgp_test::CountAllocations::Scope::kAllThreads);
    Eigen::internal::set_is_malloc_allowed(false);
    int ok = 0;
    for (int i = 0; i < 4; ++i) {
      r.request.seed = uint64_t(i + 1);
      r.request.variance_at_centre = i % 2 == 1 ? HGP_PROPAGATE_LINEARISED : HGP_PROPAGATE_UNSCENTED;
      ok += r.run() == HGP_OK;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    allocations = counter.count();
    CHECK(ok == 4);
  }
  CHECK(allocations == 0);
}

TEST_CASE("a batch of candidates with moments and costs allocates nothing", "[lib][batch][alloc]") {
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3));
  REQUIRE(loaded.status == HGP_OK);
  const hgp_limits limits{15, 3, 48};
  hgp_test::RolloutRunner r(loaded.model, limits);
  REQUIRE(r.create_status == HGP_OK);
  for (int i = 0; i < 6; ++i) r.x0_cov[i * 7] = 0.05;
  for (int i = 0; i < 3; ++i) r.S[i * 4] = 1e-3;
  REQUIRE(r.run() == HGP_OK);
  r.request.initial_mode = -2;
  constexpr int kCandidates = 8;
  std::vector<std::vector<double>> gains(kCandidates, r.K);
  std::vector<hgp_policy> policies(kCandidates);
  for (int c = 0; c < kCandidates; ++c) {
    for (int i = 0; i < 3; ++i) gains[size_t(c)][size_t(i) * 6 + i] = -0.1 * c;
    policies[size_t(c)] = r.request.policy;
    policies[size_t(c)].K = gains[size_t(c)].data();
  }
  std::vector<double> target(6, 0.2), q(36, 0.0), rw(9, 0.0);
  for (int i = 0; i < 6; ++i) q[size_t(i) * 7] = 1;
  for (int i = 0; i < 3; ++i) rw[size_t(i) * 4] = 0.1;
  hgp_cost cost{HGP_COST_QUADRATIC, 1, target.data(), q.data(), nullptr, rw.data()};
  hgp_batch_request batch{};
  batch.base = r.request;
  batch.n_candidates = kCandidates;
  batch.policies = policies.data();
  batch.cost = &cost;
  const size_t mb = hgp_moments_size(6, 4, 15), cb = hgp_cost_summary_size(15);
  std::vector<double> memory(kCandidates * (mb + cb) / 8 + 2);
  std::vector<hgp_moments> moments(kCandidates);
  std::vector<hgp_cost_summary> costs(kCandidates);
  std::vector<hgp_batch_stats> stats(kCandidates);
  for (int c = 0; c < kCandidates; ++c) {
    REQUIRE(hgp_moments_bind(&moments[size_t(c)], 6, 4, 15, memory.data() + c * (mb / 8), mb) == HGP_OK);
    REQUIRE(hgp_cost_summary_bind(&costs[size_t(c)], 15, memory.data() + kCandidates * (mb / 8) + c * (cb / 8),
                                  cb) == HGP_OK);
  }
  long allocations = 0;
  int ok = 0;
  {
    hgp_test::CountAllocations counter(hgp_test::CountAllocations::Scope::kAllThreads);
    Eigen::internal::set_is_malloc_allowed(false);
    for (int i = 0; i < 5; ++i) {
      batch.base.seed = uint64_t(i + 1);
      cost.kind = i % 2 == 0 ? HGP_COST_QUADRATIC : HGP_COST_SATURATING;
      cost.u_weight = i % 2 == 0 ? rw.data() : nullptr;
      ok += hgp_rollout_batch(loaded.model, r.workspace, &batch, nullptr, moments.data(), costs.data(),
                              stats.data()) == HGP_OK;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    allocations = counter.count();
  }
  CHECK(ok == 5);
  CHECK(costs[kCandidates - 1].steps_written == 16);
  CHECK(allocations == 0);
}
