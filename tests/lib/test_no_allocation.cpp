// Proof that a rollout allocates nothing once its workspace exists: a counting global
// operator new/delete (and, outside sanitizer builds, malloc/calloc/realloc wrappers)
// plus EIGEN_RUNTIME_NO_MALLOC with Eigen::internal::set_is_malloc_allowed(false)
// around 100 rollouts, guard and GP evaluations.
#include <catch2/catch.hpp>

// The replaced operator delete frees what the replaced operator new got from malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <atomic>
#include <cstdlib>
#include <new>

#include <Eigen/Core>

#include "hgp/hgp.h"
#include "synthetic_model.hpp"
#include "test_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void* operator new(size_t size) {
  count_allocation();
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t size) {
  count_allocation();
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(size_t size, const std::nothrow_t&) noexcept {
  count_allocation();
  return std::malloc(size ? size : 1);
}
void* operator new[](size_t size, const std::nothrow_t&) noexcept {
  count_allocation();
  return std::malloc(size ? size : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
// glibc's internal entry points: wrappers that count every C allocation too.
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* malloc(size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
}
#define HGP_TEST_COUNTS_MALLOC 1
#endif

TEST_CASE("100 rollouts after workspace creation allocate nothing", "[lib][rollout][alloc]") {
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 6;
  sizes.n_u = 3;
  sizes.n_modes = 4;
  sizes.n_transitions = 6;
  sizes.n_inducing = 24;
  sizes.n_sv = 60;
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(sizes, 3));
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
  REQUIRE(r.run() == HGP_OK);  // warm-up (first-call statics in libm / Eigen)
  // Half a full rollout's time: the paced ones below must change rungs (any build's speed).
  const int64_t tight_ns = int64_t(0.5 * r.stats.elapsed_seconds * 1e9);
  std::vector<double> xu(9, 0.1), mean(6), var(6), decisions(6);
  int32_t mode = 0;

  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0, multi_segment = 0, paced_runs = 0;
  for (int i = 0; i < 100; ++i) {
    r.request.seed = uint64_t(i);
    r.request.initial_mode = i % 2 == 0 ? -1 : 1;
    r.request.policy.u_min = i % 3 == 0 ? lo : nullptr;
    r.request.policy.u_max = i % 3 == 0 ? hi : nullptr;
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
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(ok == 100);
  CHECK(multi_segment > 0);  // the guard really split segments
  CHECK(paced_runs > 0);     // pacing really changed rungs inside the window
  CHECK(g_allocations.load() == 0);
#ifdef HGP_TEST_COUNTS_MALLOC
  // The counter works: an allocation inside the window is seen.
  g_counting = true;
  void* p = std::malloc(16);
  g_counting = false;
  std::free(p);
  CHECK(g_allocations.load() == 1);
#endif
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
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0;
  for (int i = 0; i < 3; ++i) {
    r.request.seed = uint64_t(i + 1);
    ok += r.run() == HGP_OK;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(ok == 3);
  CHECK(g_allocations.load() == 0);
}

TEST_CASE("a batch of candidates with moments and costs allocates nothing", "[lib][batch][alloc]") {
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 6;
  sizes.n_u = 3;
  sizes.n_modes = 4;
  sizes.n_transitions = 6;
  sizes.n_inducing = 24;
  sizes.n_sv = 60;
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(sizes, 3));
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
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0;
  for (int i = 0; i < 5; ++i) {
    batch.base.seed = uint64_t(i + 1);
    cost.kind = i % 2 == 0 ? HGP_COST_QUADRATIC : HGP_COST_SATURATING;
    cost.u_weight = i % 2 == 0 ? rw.data() : nullptr;
    ok += hgp_rollout_batch(loaded.model, r.workspace, &batch, nullptr, moments.data(), costs.data(),
                            stats.data()) == HGP_OK;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(ok == 5);
  CHECK(costs[kCandidates - 1].steps_written == 16);
  CHECK(g_allocations.load() == 0);
}
