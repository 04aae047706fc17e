// Tests of hgp_rollout (Algorithm 2) through the public C API on models written by
// write_model and loaded by hgp_model_load_memory: a two-mode model with a closed-form
// prediction, the split probabilities against the exact Gaussian probability,
// reproducibility, the ablation without reset maps, the not-in-table rule, the segment
// cap, request validation, deadlines, and the workspace/result API.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "hgp/hgp.h"
#include "test_support.hpp"

namespace {

using hgp_test::LoadedModel;
using hgp_test::RolloutRunner;

using hgp_test::two_mode_spec;

hgp_limits limits(int horizon, int segments, int samples) { return hgp_limits{horizon, segments, samples}; }

void setup_two_mode(RolloutRunner& r, double x0, double var0, int mode) {
  r.x0_mean = {x0};
  r.x0_cov = {var0};
  r.K = {0.0};
  r.k = {0.0};
  r.S = {0.01};
  r.request.initial_mode = mode;
  r.request.seed = 17;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

TEST_CASE("two-mode model: rollout equals the closed-form prediction", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(12, 2, 64));
  REQUIRE(r.create_status == HGP_OK);
  setup_two_mode(r, -4.5, 1e-4, 0);
  REQUIRE(r.run() == HGP_OK);
  REQUIRE(r.result.steps_written == 13);
  CHECK(r.stats.steps_completed == 12);
  CHECK(r.stats.mass_pruned == 0);
  CHECK(r.stats.mass_not_in_table == 0);
  CHECK(r.stats.covariance_repairs == 0);
  for (int t = 0; t <= 12; ++t) {
    INFO("step " << t);
    REQUIRE(r.result.n_components[t] == 1);
    CHECK(r.weight(t, 0) == 1.0);
    double mean, var;
    int mode;
    if (t <= 5) {
      mode = 0;
      mean = -4.5 + t;
      var = 1e-4 + t * 1e-4;
    } else {
      mode = 1;
      mean = 10.0 - 0.2 * (t - 6);
      var = 2e-3 + (t - 6) * 1e-4;
    }
    CHECK(r.mode(t, 0) == mode);
    CHECK_THAT(r.mean(t, 0, 0), Catch::Matchers::WithinAbs(mean, 1e-12));
    CHECK_THAT(r.cov(t, 0, 0, 0), Catch::Matchers::WithinAbs(var, 1e-12));
  }
}

TEST_CASE("without reset maps a mode change takes the destination's dynamics", "[lib][rollout]") {
  // The reset map jumps to 10; mode 1's dynamics from x5 = 0.5 give 0.5 - 0.2 = 0.3 with the
  // variance of step 5 plus mode 1's one-step variance (6e-4 + 1e-4). Before the change both
  // are the same; after it mode 1 carries on from 0.3 (its x < 0 labels are not in the table).
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner with_reset(loaded.model, limits(12, 2, 64));
  RolloutRunner without(loaded.model, limits(12, 2, 64));
  setup_two_mode(with_reset, -4.5, 1e-4, 0);
  setup_two_mode(without, -4.5, 1e-4, 0);
  without.request.ignore_reset_maps = 1;
  REQUIRE(with_reset.run() == HGP_OK);
  REQUIRE(without.run() == HGP_OK);
  for (int t = 0; t <= 12; ++t) {
    INFO("step " << t);
    REQUIRE(without.result.n_components[t] == 1);
    CHECK(without.mode(t, 0) == (t <= 5 ? 0 : 1));
    const double mean = t <= 5 ? -4.5 + t : 0.3 - 0.2 * (t - 6);
    const double var = t <= 5 ? 1e-4 + t * 1e-4 : 7e-4 + (t - 6) * 1e-4;
    CHECK_THAT(without.mean(t, 0, 0), Catch::Matchers::WithinAbs(mean, 1e-12));
    CHECK_THAT(without.cov(t, 0, 0, 0), Catch::Matchers::WithinAbs(var, 1e-12));
    if (t <= 5) CHECK(without.mean(t, 0, 0) == with_reset.mean(t, 0, 0));
  }
  CHECK_THAT(with_reset.mean(6, 0, 0), Catch::Matchers::WithinAbs(10.0, 1e-12));
}

TEST_CASE("without a mode change the reset-map switch changes nothing", "[lib][rollout]") {
  // Mode 1 has no transition out (a guard label 0 is ruled "stays"): bit for bit the same
  // rollout with and without reset maps.
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner a(loaded.model, limits(8, 2, 64));
  RolloutRunner b(loaded.model, limits(8, 2, 64));
  setup_two_mode(a, 5.0, 0.3, 1);
  setup_two_mode(b, 5.0, 0.3, 1);
  b.request.ignore_reset_maps = 1;
  REQUIRE(a.run() == HGP_OK);
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) == 0);
  b.request.ignore_reset_maps = 2;
  CHECK(b.run() == HGP_ERR_BAD_REQUEST);
}

TEST_CASE("split probabilities match the Gaussian probability of the guard region", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  const int samples = 4000;
  RolloutRunner a(loaded.model, limits(1, 2, samples));
  RolloutRunner b(loaded.model, limits(1, 2, samples));
  setup_two_mode(a, 0.3, 1.0, 0);
  setup_two_mode(b, 0.3, 1.0, 0);
  b.request.seed = 18;
  REQUIRE(a.run() == HGP_OK);
  REQUIRE(b.run() == HGP_OK);
  const double p1 = normal_cdf(0.3);  // P(x > 0)
  const double tolerance = 4 * std::sqrt(p1 * (1 - p1) / samples);
  for (RolloutRunner* r : {&a, &b}) {
    REQUIRE(r->result.n_components[1] == 2);
    CHECK(r->mode(1, 0) == 0);
    CHECK(r->mode(1, 1) == 1);
    CHECK(std::fabs(r->weight(1, 1) - p1) < tolerance);
    CHECK(r->weight(1, 0) + r->weight(1, 1) == Approx(1.0).epsilon(1e-15));
    // Mode 1 is the reset map's constant; mode 0 is E[x | x < 0] + 1.
    CHECK_THAT(r->mean(1, 1, 0), Catch::Matchers::WithinAbs(10.0, 1e-12));
    CHECK_THAT(r->cov(1, 1, 0, 0), Catch::Matchers::WithinAbs(2e-3, 1e-12));
    const double truncated_mean = 0.3 - std::exp(-0.045) / std::sqrt(2 * M_PI) / normal_cdf(-0.3);
    CHECK(std::fabs(r->mean(1, 0, 0) - (truncated_mean + 1)) < 0.06);
  }
  CHECK(a.weight(1, 1) != b.weight(1, 1));  // another seed, another draw
}

TEST_CASE("the same seed gives a bit-identical result", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec({0.4, 0.6}));
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner a(loaded.model, limits(10, 2, 100));
  RolloutRunner b(loaded.model, limits(10, 2, 100));
  setup_two_mode(a, -0.5, 0.5, -1);
  setup_two_mode(b, -0.5, 0.5, -1);
  REQUIRE(a.run() == HGP_OK);
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) == 0);
  REQUIRE(a.run() == HGP_OK);  // a reused workspace gives the same again
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) == 0);
  b.request.seed = 99;
  REQUIRE(b.run() == HGP_OK);
  CHECK(std::memcmp(a.result_memory.data(), b.result_memory.data(), a.result_bytes()) != 0);
  // Step 0 is the prior over modes.
  CHECK(a.result.n_components[0] == 2);
  CHECK(a.weight(0, 0) == Approx(0.4));
  CHECK(a.weight(0, 1) == Approx(0.6));
}

TEST_CASE("a guard prediction outside the transition table stays in its mode", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(5, 2, 32));
  setup_two_mode(r, -3.0, 1e-4, 1);  // mode 1 in the x < 0 region: guard says 0, 1->0 not allowed
  REQUIRE(r.run() == HGP_OK);
  for (int t = 0; t <= 5; ++t) {
    REQUIRE(r.result.n_components[t] == 1);
    CHECK(r.mode(t, 0) == 1);
    CHECK_THAT(r.mean(t, 0, 0), Catch::Matchers::WithinAbs(-3.0 - 0.2 * t, 1e-12));
  }
  CHECK(r.stats.mass_not_in_table == Approx(5.0));  // weight 1 at each of 5 steps
}

TEST_CASE("the segment cap keeps the heaviest mode and reports the pruned mass", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(1, 1, 2000));
  setup_two_mode(r, 0.3, 1.0, 0);
  REQUIRE(r.run() == HGP_OK);
  REQUIRE(r.result.n_components[1] == 1);
  CHECK(r.mode(1, 0) == 1);
  CHECK(r.weight(1, 0) == 1.0);
  CHECK(std::fabs(r.stats.mass_pruned - normal_cdf(-0.3)) < 0.05);
  CHECK(r.stats.segments_max == 1);
}

TEST_CASE("light components are pruned and their mass reported; a negative prune_weight keeps all",
          "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec({1 - 1e-8, 1e-8}));
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(1, 2, 2000));
  setup_two_mode(r, 2.6, 1.0, -1);  // the prior's mode 1 weighs 1e-8; P(x < 0) = 0.0047
  REQUIRE(r.run() == HGP_OK);       // default 1e-6: the prior's mode 1 goes
  REQUIRE(r.result.n_components[0] == 1);
  CHECK(r.mode(0, 0) == 0);
  REQUIRE(r.result.n_components[1] == 2);  // the split back into mode 0 is above 1e-6
  CHECK_THAT(r.stats.mass_pruned, Catch::Matchers::WithinRel(1e-8, 1e-6));

  r.request.prune_weight = 0.01;  // now that split goes too
  REQUIRE(r.run() == HGP_OK);
  REQUIRE(r.result.n_components[1] == 1);
  CHECK(r.mode(1, 0) == 1);
  CHECK(r.weight(1, 0) == 1.0);
  CHECK(std::fabs(r.stats.mass_pruned - normal_cdf(-2.6)) < 0.003);
  CHECK(r.stats.mass_pruned > 1e-3);

  r.request.prune_weight = -1;  // the paper's setting
  REQUIRE(r.run() == HGP_OK);
  CHECK(r.result.n_components[0] == 2);
  CHECK(r.result.n_components[1] == 2);
  CHECK(r.stats.mass_pruned == 0);

  r.request.prune_weight = 0.9;  // a segment keeps its heaviest split, a step its heaviest mode
  REQUIRE(r.run() == HGP_OK);
  CHECK(r.result.n_components[0] == 1);
  CHECK(r.result.n_components[1] == 1);
  CHECK(r.weight(1, 0) == 1.0);
  for (const double bad : {1.0, 2.0, std::nan("")}) {
    r.request.prune_weight = bad;
    CHECK(r.run() == HGP_ERR_BAD_REQUEST);
  }
}

TEST_CASE("bad requests are refused before any work", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(5, 2, 16));
  auto expect = [&](hgp_status status) {
    CHECK(r.run() == status);
    CHECK(r.result.steps_written == 0);
    setup_two_mode(r, -1.0, 1e-2, 0);
    r.request.horizon = 5;
    r.request.mc_samples = 0;
    r.request.max_segments = 0;
    r.request.ut = hgp_ut_params{1, 0, 2};
  };
  setup_two_mode(r, -1.0, 1e-2, 0);
  REQUIRE(r.run() == HGP_OK);
  r.x0_mean = {NAN};
  expect(HGP_ERR_BAD_REQUEST);
  r.x0_cov = {-1.0};
  expect(HGP_ERR_BAD_REQUEST);
  r.S = {INFINITY};
  expect(HGP_ERR_BAD_REQUEST);
  r.S = {-0.5};
  expect(HGP_ERR_BAD_REQUEST);
  r.request.horizon = 6;
  expect(HGP_ERR_OVER_LIMIT);
  r.request.horizon = 0;
  expect(HGP_ERR_BAD_REQUEST);
  r.request.mc_samples = 17;
  expect(HGP_ERR_OVER_LIMIT);
  r.request.max_segments = 3;
  expect(HGP_ERR_OVER_LIMIT);
  r.request.initial_mode = 2;
  expect(HGP_ERR_BAD_REQUEST);
  r.request.ut.alpha = -1;
  expect(HGP_ERR_BAD_REQUEST);
  r.K = {0.0, 0.0};  // two policy steps for a horizon of 5
  r.k = {0.0, 0.0};
  r.S = {0.01, 0.01};
  expect(HGP_ERR_BAD_REQUEST);
  r.K = {0.0};
  r.k = {0.0};
  r.S = {0.01};
  const double lo = 1, hi = -1;
  r.request.policy.u_min = &lo;
  r.request.policy.u_max = &hi;
  expect(HGP_ERR_BAD_REQUEST);
  r.request.policy.u_min = nullptr;
  r.request.policy.u_max = nullptr;
  CHECK(hgp_rollout(loaded.model, r.workspace, nullptr, &r.result, nullptr) == HGP_ERR_NULL_ARGUMENT);
}

TEST_CASE("a 2-d x0 covariance must be symmetric and PSD", "[lib][rollout]") {
  hgp::ModelSpec spec = two_mode_spec();
  spec.n_x = 2;
  spec.mode_gp = {hgp_test::constant_gp(3, {1.0, 0.0}, 5e-5, 5e-5),
                  hgp_test::constant_gp(3, {-0.2, 0.0}, 4e-5, 6e-5)};
  spec.transitions[0].reset = hgp_test::constant_gp(3, {10.0, 0.0}, 1e-3, 1e-3);
  spec.guard = hgp_test::bisector_guard({-1, 0, 0}, {1, 0, 0}, 0, 1, 0.01);
  LoadedModel loaded(spec);
  REQUIRE(loaded.status == HGP_OK);
  RolloutRunner r(loaded.model, limits(3, 2, 16));
  r.x0_mean = {-2, 0};
  r.K = {0, 0};
  r.k = {0};
  r.S = {0.01};
  r.request.initial_mode = 0;
  r.x0_cov = {1, 0.5, 0.4, 1};  // not symmetric
  CHECK(r.run() == HGP_ERR_BAD_REQUEST);
  r.x0_cov = {1, 2, 2, 1};  // indefinite
  CHECK(r.run() == HGP_ERR_BAD_REQUEST);
  r.x0_cov = {1, 1, 1, 1};  // singular PSD is fine
  CHECK(r.run() == HGP_OK);
  r.x0_cov = {0, 0, 0, 0};  // a deterministic start too
  CHECK(r.run() == HGP_OK);
  CHECK(r.stats.covariance_repairs == 0);
  // A result made for another state dimension is a mismatch.
  LoadedModel other(two_mode_spec());
  RolloutRunner one_d(other.model, limits(3, 2, 16));
  CHECK(hgp_rollout(loaded.model, r.workspace, &r.request, &one_d.result, nullptr) == HGP_ERR_MODEL_MISMATCH);
  CHECK(hgp_rollout(other.model, r.workspace, &r.request, &r.result, nullptr) == HGP_ERR_MODEL_MISMATCH);
}

TEST_CASE("a past deadline stops after the first step with the steps written", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  RolloutRunner r(loaded.model, limits(8, 2, 16));
  setup_two_mode(r, -4.5, 1e-4, 0);
  r.request.deadline_ns = 1;
  CHECK(r.run() == HGP_ERR_DEADLINE);
  CHECK(r.result.steps_written == 2);
  CHECK(r.stats.steps_completed == 1);
  CHECK_THAT(r.mean(1, 0, 0), Catch::Matchers::WithinAbs(-3.5, 1e-12));
}

TEST_CASE("clipped policies run and stay within the clip", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  RolloutRunner r(loaded.model, limits(6, 2, 64));
  setup_two_mode(r, -4.5, 1e-2, 0);
  r.K = {1.0};
  const double lo = -0.1, hi = 0.1;
  r.request.policy.u_min = &lo;
  r.request.policy.u_max = &hi;
  REQUIRE(r.run() == HGP_OK);
  for (int t = 0; t <= 6; ++t) {
    double total = 0;
    for (int c = 0; c < r.result.n_components[t]; ++c) {
      total += r.weight(t, c);
      CHECK(r.cov(t, c, 0, 0) > 0);
    }
    CHECK(total == Approx(1.0).epsilon(1e-14));
  }
  CHECK_THAT(r.mean(3, 0, 0), Catch::Matchers::WithinAbs(-1.5, 1e-12));
}

TEST_CASE("workspace and result API: limits, alignment, sizes, single evaluations", "[lib][rollout]") {
  LoadedModel loaded(two_mode_spec());
  REQUIRE(loaded.status == HGP_OK);
  size_t bytes = 0;
  hgp_limits bad{0, 2, 16};
  CHECK(hgp_workspace_size(loaded.model, &bad, &bytes) == HGP_ERR_BAD_LIMITS);
  bad = hgp_limits{5, 2, -1};
  CHECK(hgp_workspace_size(loaded.model, &bad, &bytes) == HGP_ERR_BAD_LIMITS);
  const hgp_limits good{5, 2, 16};
  REQUIRE(hgp_workspace_size(loaded.model, &good, &bytes) == HGP_OK);
  hgp_test::AlignedBuffer memory(bytes + 64);
  hgp_workspace* ws = nullptr;
  CHECK(hgp_workspace_create(loaded.model, &good, memory.data + 8, bytes, &ws) == HGP_ERR_BAD_ALIGNMENT);
  CHECK(hgp_workspace_create(loaded.model, &good, memory.data, bytes - 1, &ws) == HGP_ERR_WORKSPACE_TOO_SMALL);
  CHECK(ws == nullptr);
  REQUIRE(hgp_workspace_create(loaded.model, &good, memory.data, bytes, &ws) == HGP_OK);

  int32_t mode = -1;
  double decision = 0;
  const double right[2] = {0.5, 0.0}, left[2] = {-0.5, 3.0};
  REQUIRE(hgp_guard_predict(loaded.model, ws, right, &mode, &decision) == HGP_OK);
  CHECK(mode == 1);
  CHECK(decision < 0);
  REQUIRE(hgp_guard_predict(loaded.model, ws, left, &mode, nullptr) == HGP_OK);
  CHECK(mode == 0);
  double mean = 0, var = 0;
  REQUIRE(hgp_gp_predict(loaded.model, ws, 0, -1, right, &mean, &var) == HGP_OK);
  CHECK(mean == 1.0);
  CHECK(var == Approx(1e-4));
  REQUIRE(hgp_gp_predict(loaded.model, ws, -1, 0, right, &mean, &var) == HGP_OK);
  CHECK(mean == 10.0);
  CHECK(hgp_gp_predict(loaded.model, ws, 2, -1, right, &mean, &var) == HGP_ERR_BAD_REQUEST);
  CHECK(hgp_gp_predict(loaded.model, ws, -1, 1, right, &mean, &var) == HGP_ERR_BAD_REQUEST);
  hgp_workspace_free(ws);  // caller memory: a no-op

  hgp_rollout_result result;
  std::vector<double> small(4);
  CHECK(hgp_result_bind(&result, 1, 5, 2, small.data(), 32) == HGP_ERR_WORKSPACE_TOO_SMALL);
  CHECK(hgp_result_size(1, 5, 2) == 6 * 2 * 3 * 8 + (6 + 12) * 4);
  hgp_rollout_request request;
  hgp_rollout_request_init(&request);
  CHECK(request.initial_mode == -1);
  CHECK(request.ut.alpha == 1);
  CHECK(request.ut.kappa == 2);
}
