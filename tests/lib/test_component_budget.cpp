// Tests of hgp_rollout_request.component_budget (several components per mode, reduced by
// Runnalls' rule) through the public C API: validation, the budget kept, mode probabilities
// and per-mode moments equal to one Gaussian per mode where the dynamics are linear (moment
// matching then commutes with propagation), with a budget as large as the modes too, and
// reproducibility.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "hgp/hgp.h"
#include "test_support.hpp"

namespace {

using hgp_test::LoadedModel;
using hgp_test::RolloutRunner;

// Starts in mode 0 at x ~ N(-2, 1): every step a slice crosses x = 0 and is reset to x = 10
// in mode 1, where it drifts by -0.2 a step. With one Gaussian per mode the slices merge;
// with a budget they stay apart (means 10, 9.8, 9.6, ...).
void setup(RolloutRunner& r, int budget) {
  r.x0_mean = {-2.0};
  r.x0_cov = {1.0};
  r.K = {0.0};
  r.k = {0.0};
  r.S = {0.01};
  r.request.initial_mode = 0;
  r.request.seed = 5;
  r.request.component_budget = budget;
}

struct ModeMoments {
  double weight = 0, mean = 0, second = 0;
};

// Weight, mean and E[x^2] of mode j at step t (1-d model).
ModeMoments mode_moments(const RolloutRunner& r, int t, int j) {
  ModeMoments m;
  for (int c = 0; c < r.result.n_components[t]; ++c) {
    if (r.mode(t, c) != j) continue;
    const double w = r.weight(t, c), mu = r.mean(t, c, 0);
    m.weight += w;
    m.mean += w * mu;
    m.second += w * (r.cov(t, c, 0, 0) + mu * mu);
  }
  if (m.weight > 0) {
    m.mean /= m.weight;
    m.second /= m.weight;
  }
  return m;
}

}  // namespace

TEST_CASE("a component budget is validated against the segment cap", "[lib][budget]") {
  LoadedModel loaded(hgp_test::two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, hgp_limits{8, 4, 200});
  setup(r, -1);
  CHECK(r.run() == HGP_ERR_BAD_REQUEST);
  setup(r, 5);
  CHECK(r.run() == HGP_ERR_OVER_LIMIT);  // above the workspace's 4
  r.request.max_segments = 2;
  r.request.component_budget = 3;
  CHECK(r.run() == HGP_ERR_OVER_LIMIT);  // above the request's cap
  r.request.max_segments = 0;
  r.request.component_budget = 4;
  CHECK(r.run() == HGP_OK);
  hgp_rollout_request fresh;
  hgp_rollout_request_init(&fresh);
  CHECK(fresh.component_budget == 0);  // one Gaussian per mode unless asked
}

TEST_CASE("with a budget, slices stay apart and the mode probabilities and moments are kept",
          "[lib][budget]") {
  LoadedModel loaded(hgp_test::two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  const int horizon = 10;
  RolloutRunner off(loaded.model, hgp_limits{horizon, 4, 400});
  RolloutRunner budget(loaded.model, hgp_limits{horizon, 4, 400});
  setup(off, 0);
  setup(budget, 4);
  REQUIRE(off.run() == HGP_OK);
  REQUIRE(budget.run() == HGP_OK);
  int most = 0;
  for (int t = 0; t <= horizon; ++t) {
    REQUIRE(off.result.n_components[t] <= 2);
    REQUIRE(budget.result.n_components[t] <= 4);
    most = std::max(most, budget.result.n_components[t]);
    double total = 0;
    for (int c = 0; c < budget.result.n_components[t]; ++c) {
      total += budget.weight(t, c);
      if (c > 0) CHECK(budget.mode(t, c - 1) <= budget.mode(t, c));  // by mode
    }
    CHECK(total == Approx(1.0).epsilon(1e-12));
    for (int j = 0; j < 2; ++j) {
      const ModeMoments a = mode_moments(off, t, j), b = mode_moments(budget, t, j);
      INFO("step " << t << " mode " << j);
      CHECK(std::fabs(a.weight - b.weight) < 1e-12);
      CHECK(std::fabs(a.mean - b.mean) < 1e-9);
      CHECK(std::fabs(a.second - b.second) < 1e-9 * std::fmax(1.0, a.second));
    }
  }
  CHECK(most == 4);  // the budget was used, and reduced to
  CHECK(budget.stats.segments_max == 4);
  // Mode 1 at the end holds slices 0.2 apart: their spread is not one broad Gaussian's.
  const int t = horizon;
  double narrowest = INFINITY;
  for (int c = 0; c < budget.result.n_components[t]; ++c)
    if (budget.mode(t, c) == 1) narrowest = std::fmin(narrowest, budget.cov(t, c, 0, 0));
  double broad = 0;
  for (int c = 0; c < off.result.n_components[t]; ++c)
    if (off.mode(t, c) == 1) broad = off.cov(t, c, 0, 0);
  CHECK(narrowest < 0.5 * broad);
}

TEST_CASE("a budget as small as the modes keeps their probabilities and moments too", "[lib][budget]") {
  // Both modes from the start (prior 0.4 / 0.6): once mode 0 is pruned, a budget of 2 keeps
  // two components of mode 1 where one per mode merges them; the modes' moments agree.
  LoadedModel loaded(hgp_test::two_mode_spec({0.4, 0.6}));
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner off(loaded.model, hgp_limits{12, 2, 300});
  RolloutRunner small(loaded.model, hgp_limits{12, 2, 300});
  for (RolloutRunner* r : {&off, &small}) {
    setup(*r, r == &off ? 0 : 2);
    r->x0_mean = {-0.5};
    r->x0_cov = {0.5};
    r->request.initial_mode = -1;
    REQUIRE(r->run() == HGP_OK);
  }
  for (int t = 0; t <= 12; ++t) {
    REQUIRE(small.result.n_components[t] <= 2);
    for (int j = 0; j < 2; ++j) {
      const ModeMoments a = mode_moments(off, t, j), b = mode_moments(small, t, j);
      INFO("step " << t << " mode " << j);
      CHECK(std::fabs(a.weight - b.weight) < 1e-12);
      CHECK(std::fabs(a.mean - b.mean) < 1e-9);
      CHECK(std::fabs(a.second - b.second) < 1e-9 * std::fmax(1.0, a.second));
    }
  }
}

TEST_CASE("a budgeted rollout is bit-identical for a fixed seed", "[lib][budget]") {
  LoadedModel loaded(hgp_test::two_mode_spec({0.5, 0.5}));
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner a(loaded.model, hgp_limits{10, 6, 200});
  RolloutRunner b(loaded.model, hgp_limits{10, 6, 200});
  setup(a, 6);
  setup(b, 6);
  a.request.initial_mode = b.request.initial_mode = -1;
  REQUIRE(a.run() == HGP_OK);
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) == 0);
  REQUIRE(a.run() == HGP_OK);  // a reused workspace, after a run that left its own state
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) == 0);
  b.request.seed = 6;
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) != 0);
}
