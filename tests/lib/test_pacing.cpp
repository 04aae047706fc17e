// Pacing (hgp_rollout_request.pace_min_mc_samples): a rollout that would not finish its
// horizon by the deadline makes its remaining steps cheaper instead of stopping. Checked
// against the unpaced rollout of the same request: identical while nothing needs to
// change, identical up to the step pacing began, then a complete, valid mixture.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <vector>

#include "hgp/hgp.h"
#include "synthetic_model.hpp"
#include "test_support.hpp"

namespace {

// The small synthetic model and a runner for 60 steps, 4 components, 256 samples, set up.
struct PacingSetup {
  PacingSetup()
      : loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3)), runner(loaded.model, hgp_limits{60, 4, 256}) {
    REQUIRE(loaded.status == HGP_OK);
    REQUIRE(runner.create_status == HGP_OK);
    hgp_test::use_stable_diagonal_policy(runner);
  }
  hgp_test::LoadedModel loaded;
  hgp_test::RolloutRunner runner;
};

// The result's arrays of steps 0..last.
std::vector<double> steps_of(const hgp_test::RolloutRunner& r, int last) {
  std::vector<double> out;
  for (int t = 0; t <= last; ++t) {
    out.push_back(r.result.n_components[t]);
    for (int c = 0; c < r.result.n_components[t]; ++c) {
      out.push_back(r.mode(t, c));
      out.push_back(r.weight(t, c));
      for (int i = 0; i < r.n_x; ++i) out.push_back(r.mean(t, c, i));
      for (int i = 0; i < r.n_x; ++i)
        for (int j = 0; j < r.n_x; ++j) out.push_back(r.cov(t, c, i, j));
    }
  }
  return out;
}

// A stall of the rollout's own thread, 300 ms, from a SIGALRM handler (nanosleep is
// async-signal-safe): what a host descheduling the vCPU looks like to the rollout.
std::atomic<bool> g_stalled{false};
void stall_handler(int) {
  const timespec t{0, 300000000};
  nanosleep(&t, nullptr);
  g_stalled = true;
}

}  // namespace

TEST_CASE("pacing changes nothing when the deadline is far", "[lib][rollout][pacing]") {
  PacingSetup setup_60;
  hgp_test::RolloutRunner& r = setup_60.runner;
  REQUIRE(r.run() == HGP_OK);
  CHECK(r.stats.paced_at_step == 0);
  const std::vector<double> reference = steps_of(r, 60);
  r.request.pace_min_mc_samples = 8;
  r.request.deadline_ns = hgp::monotonic_ns() + 60000000000LL;
  REQUIRE(r.run() == HGP_OK);
  CHECK(r.stats.paced_at_step == 0);
  CHECK(r.stats.mc_samples == 256);
  CHECK(r.stats.max_segments_used == 4);
  CHECK(r.stats.variance_at_centre_used == 0);
  CHECK(steps_of(r, 60) == reference);
}

TEST_CASE("a rollout behind its deadline finishes the horizon with cheaper steps",
          "[lib][rollout][pacing]") {
  PacingSetup setup_60;
  hgp_test::RolloutRunner& r = setup_60.runner;
  // The unpaced reference, and its typical duration (median of 3).
  std::vector<double> seconds;
  for (int i = 0; i < 3; ++i) {
    REQUIRE(r.run() == HGP_OK);
    seconds.push_back(r.stats.elapsed_seconds);
  }
  std::sort(seconds.begin(), seconds.end());
  const int64_t budget_ns = int64_t(0.4 * seconds[1] * 1e9);
  REQUIRE(r.stats.segments_max > 1);  // the guard splits: the component cap matters
  const std::vector<double> reference = steps_of(r, 60);

  // Without pacing, 40 % of the time stops the rollout short.
  r.request.deadline_ns = hgp::monotonic_ns() + budget_ns;
  CHECK(r.run() == HGP_ERR_DEADLINE);
  CHECK(r.stats.steps_completed < 60);

  // With pacing it finishes. A machine stall can still make an attempt miss: 3 tries.
  r.request.pace_min_mc_samples = 8;
  hgp_status status = HGP_ERR_DEADLINE;
  for (int attempt = 0; attempt < 3 && status != HGP_OK; ++attempt) {
    r.request.deadline_ns = hgp::monotonic_ns() + budget_ns;
    status = r.run();
    WARN("attempt " << attempt << ": status " << status << ", steps " << r.stats.steps_completed << ", paced at " << r.stats.paced_at_step << ", samples " << r.stats.mc_samples << ", centre " << r.stats.variance_at_centre_used << ", segments " << r.stats.max_segments_used << ", elapsed " << r.stats.elapsed_seconds * 1e3 << " ms of budget " << budget_ns * 1e-6);
  }
  REQUIRE(status == HGP_OK);
  CHECK(r.stats.steps_completed == 60);
  const int paced = r.stats.paced_at_step;
  REQUIRE(paced >= 1);
  REQUIRE(paced <= 60);
  CHECK((r.stats.mc_samples < 256 || r.stats.variance_at_centre_used == 1 ||
         r.stats.max_segments_used < 4));
  CHECK(r.stats.mc_samples >= 8);
  // Steps 0..paced-1 were computed as in the unpaced rollout: bit for bit.
  const std::vector<double> before = steps_of(r, paced - 1);
  CHECK(std::equal(before.begin(), before.end(), reference.begin()));
  // Every step a mixture: weights sum to 1, within the final cap, PSD diagonals.
  for (int t = 0; t <= 60; ++t) {
    INFO("step " << t);
    REQUIRE(r.result.n_components[t] >= 1);
    REQUIRE(r.result.n_components[t] <= 4);
    double total = 0;
    for (int c = 0; c < r.result.n_components[t]; ++c) {
      total += r.weight(t, c);
      for (int i = 0; i < r.n_x; ++i) CHECK(r.cov(t, c, i, i) > 0);
    }
    CHECK(total == Approx(1.0).epsilon(1e-12));
  }
  CHECK(r.result.n_components[60] <= r.stats.max_segments_used);
}

TEST_CASE("a negative pacing floor is a bad request", "[lib][rollout][pacing]") {
  hgp_test::LoadedModel loaded(hgp_test::synthetic_model(hgp_test::small_synthetic_sizes(), 3));
  hgp_test::RolloutRunner r(loaded.model, hgp_limits{5, 2, 16});
  hgp_test::use_stable_diagonal_policy(r);
  r.request.pace_min_mc_samples = -1;
  CHECK(r.run() == HGP_ERR_BAD_REQUEST);
}

TEST_CASE("one stalled step does not pace a rollout that has time left", "[lib][rollout][pacing]") {
  PacingSetup setup_60;
  hgp_test::RolloutRunner& r = setup_60.runner;
  REQUIRE(r.run() == HGP_OK);
  const double full_s = r.stats.elapsed_seconds;
  // Time for the stall and the whole rollout 10 times over, with 150 ms to spare: pacing on
  // the steps' typical rate never fires; on their mean (300 ms over the ~20 steps before
  // the stall, times the ~40 left) it would.
  struct sigaction action {}, previous {};
  action.sa_handler = stall_handler;
  sigemptyset(&action.sa_mask);
  REQUIRE(sigaction(SIGALRM, &action, &previous) == 0);
  r.request.pace_min_mc_samples = 8;
  hgp_status status = HGP_ERR_DEADLINE;
  int paced = -1;
  double elapsed = 0;
  // A real machine stall can still push an attempt past its deadline: 3 tries.
  for (int attempt = 0; attempt < 3 && !(status == HGP_OK && paced == 0); ++attempt) {
    g_stalled = false;
    itimerval timer{};
    timer.it_value.tv_usec = long(0.3 * full_s * 1e6) + 1;
    r.request.deadline_ns = hgp::monotonic_ns() + int64_t((0.45 + 10 * full_s) * 1e9);
    REQUIRE(setitimer(ITIMER_REAL, &timer, nullptr) == 0);
    status = r.run();
    const itimerval off{};
    setitimer(ITIMER_REAL, &off, nullptr);
    paced = r.stats.paced_at_step;
    elapsed = r.stats.elapsed_seconds;
    REQUIRE(g_stalled.load());  // the stall happened, inside the rollout
  }
  sigaction(SIGALRM, &previous, nullptr);
  INFO("full rollout " << full_s * 1e3 << " ms, stalled one " << elapsed * 1e3 << " ms");
  CHECK(elapsed >= 0.3);
  CHECK(status == HGP_OK);
  CHECK(paced == 0);
  CHECK(r.stats.mc_samples == 256);
}
