// Admission: run as asked, degrade (samples, then the centre-point variance, then
// components) or refuse; with a cost tracker, by the learned load and occupancy; a
// linearised request priced at its own step and degraded without leaving it.
#include <catch2/catch.hpp>

#include <string>

#include "admission.hpp"

namespace {
hgpd::CostModel cost() {
  hgpd::CostModel c;
  c.fixed_s = 1e-4;
  c.per_step_s = 1e-5;
  c.per_step_centre_s = 6e-6;
  c.per_step_linearised_s = 3e-6;
  c.per_sample_s = 1e-7;
  return c;
}
constexpr int64_t kNow = int64_t(1) << 40;  // some CLOCK_MONOTONIC time, ns
hgpd::AdmissionInput input(double budget_s) {
  hgpd::AdmissionInput in;
  in.horizon = 100;
  in.mc_samples = 256;
  in.components = 4;
  in.min_mc_samples = 32;
  in.n_modes = 4;
  in.budget_s = budget_s;
  in.now_ns = kNow + 1000;
  return in;
}
}  // namespace

TEST_CASE("admission runs a request that fits as asked", "[daemon][admission]") {
  const double full = cost().rollout_s(100, 4, 256);
  const hgpd::Admission a = hgpd::admit(cost(), input(full * 1.01));
  CHECK(a.decision == hgpd::Admission::kRun);
  CHECK(a.mc_samples == 256);
  CHECK(a.components == 4);
}

TEST_CASE("admission lowers the samples first, then the components", "[daemon][admission]") {
  const hgpd::CostModel c = cost();
  hgpd::Admission a = hgpd::admit(c, input(c.rollout_s(100, 4, 128)));
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.mc_samples == 128);
  CHECK(a.components == 4);
  CHECK(std::string(a.message).find("256 -> 128") != std::string::npos);

  CHECK(a.propagation == HGP_PROPAGATE_UNSCENTED);

  // 32 samples at 4 components do not fit, the centre-point variance does.
  a = hgpd::admit(c, input(c.rollout_s(100, 4, 32, HGP_PROPAGATE_CENTRE_VARIANCE)));
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.mc_samples == 32);  // never below --min-mc-samples
  CHECK(a.propagation == HGP_PROPAGATE_CENTRE_VARIANCE);
  CHECK(a.components == 4);
  CHECK(std::string(a.message).find("propagation centre") != std::string::npos);

  a = hgpd::admit(c, input(c.rollout_s(100, 2, 32, HGP_PROPAGATE_CENTRE_VARIANCE)));
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.mc_samples == 32);
  CHECK(a.propagation == HGP_PROPAGATE_CENTRE_VARIANCE);
  CHECK(a.components == 2);
  CHECK(a.predicted_s <= c.rollout_s(100, 2, 32, HGP_PROPAGATE_CENTRE_VARIANCE));
}

TEST_CASE("admission refuses what cannot meet the deadline even degraded", "[daemon][admission]") {
  const hgpd::CostModel c = cost();
  const hgpd::Admission a = hgpd::admit(c, input(c.rollout_s(100, 1, 32, HGP_PROPAGATE_CENTRE_VARIANCE) * 0.5));
  CHECK(a.decision == hgpd::Admission::kRefuse);
  CHECK(std::string(a.message).find("cannot be met") != std::string::npos);
  CHECK(hgpd::admit(c, input(-1.0)).decision == hgpd::Admission::kRefuse);
}

TEST_CASE("components beyond the model's modes cost nothing extra", "[daemon][admission]") {
  const hgpd::CostModel c = cost();
  hgpd::AdmissionInput in = input(c.rollout_s(100, 2, 256));
  in.n_modes = 2;
  CHECK(hgpd::admit(c, in).decision == hgpd::Admission::kRun);
}

TEST_CASE("admission predicts with the tracker's load and occupancy", "[daemon][admission]") {
  const hgpd::CostModel c = cost();
  hgpd::CostTracker tracker(4, 4);
  hgpd::AdmissionInput in = input(c.rollout_s(100, 4, 256) * 1.01);
  in.tracker = &tracker;
  CHECK(hgpd::admit(c, in).decision == hgpd::Admission::kRun);  // fresh: calibration as is
  // The machine turned out 3x slower than calibrated: the same request must degrade.
  for (int i = 0; i < 80; ++i) tracker.record(4, 100, 400, 1.0, 3.0, kNow + i);
  CHECK(tracker.time_scale() == Approx(3.0).epsilon(0.01));
  hgpd::Admission a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.predicted_s <= in.budget_s);
  CHECK(a.predicted_s == Approx(tracker.planning_scale(kNow) * a.estimated_s));
  CHECK(tracker.spread() < 0.05);  // every rollout took exactly 3x: only the approach is left
  // Only ~2 of 4 components alive per step: a budget for 2 components fits the full request.
  hgpd::CostTracker half(4, 4);
  for (int i = 0; i < 80; ++i) half.record(4, 100, 200, 1.0, 1.0, kNow + i);
  CHECK(half.occupancy(4) == Approx(2.0).epsilon(0.01));
  CHECK(half.occupancy(1) == 1.0);
  in.tracker = &half;
  in.budget_s = c.rollout_s(100, 2.0, 256) * 1.01;
  CHECK(hgpd::admit(c, in).decision == hgpd::Admission::kRun);
}

TEST_CASE("one slow rollout moves the learned load by a bounded step", "[daemon][admission]") {
  hgpd::CostTracker tracker(2, 2);
  tracker.record(2, 10, 20, 1.0, 1000.0, kNow);  // e.g. a worker preempted for a second
  CHECK(tracker.time_scale() <= 1 + hgpd::CostTracker::kWeight * (hgpd::CostTracker::kMaxRatio - 1) + 1e-12);
  tracker.record(2, 0, 0, 1.0, 1.0, kNow);        // nothing run: ignored
  tracker.record(2, 10, 20, 0.0, 1.0, kNow);      // no estimate: ignored
  CHECK(tracker.time_scale() > 1.0);
  CHECK(tracker.occupancy(2) <= 2.0);
  CHECK(tracker.occupancy(7) == tracker.occupancy(2));  // caps beyond the limit clamp
}

TEST_CASE("rollout times that vary make admission plan with a margin", "[daemon][admission]") {
  hgpd::CostTracker steady(1, 1), noisy(1, 1);
  for (int i = 0; i < 160; ++i) {
    steady.record(1, 10, 10, 1.0, 2.0, kNow + i);
    noisy.record(1, 10, 10, 1.0, i % 2 ? 1.5 : 2.5, kNow + i);
  }
  CHECK(steady.planning_scale(kNow + 160) == Approx(2.0).epsilon(0.01));
  CHECK(noisy.time_scale() == Approx(2.0).epsilon(0.1));
  CHECK(noisy.spread() > 0.1);
  CHECK(noisy.planning_scale(kNow + 160) > 2.3);
}

TEST_CASE("admission keeps room to pace at the cheapest rung", "[daemon][admission]") {
  // Pacing can save a slow rollout only down to the cheapest rung: what fits there with the
  // usual margin but not with kCheapestRungMargin deviations is refused, not run to be
  // truncated.
  const hgpd::CostModel c = cost();
  hgpd::CostTracker noisy(4, 4);
  for (int i = 0; i < 160; ++i) noisy.record(1, 10, 10, 1.0, i % 2 ? 1.5 : 2.5, kNow + i);
  hgpd::AdmissionInput in = input(0);
  in.tracker = &noisy;
  const double cheapest = c.rollout_s(100, noisy.occupancy(1), 32, HGP_PROPAGATE_CENTRE_VARIANCE);
  const double usual = noisy.planning_scale(in.now_ns) * cheapest;
  const double wide = noisy.planning_scale(in.now_ns, hgpd::CostTracker::kCheapestRungMargin) * cheapest;
  REQUIRE(wide > 1.2 * usual);
  in.budget_s = 1.05 * usual;
  hgpd::Admission a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRefuse);
  CHECK(std::string(a.message).find("room for a slow one") != std::string::npos);
  in.budget_s = 1.01 * wide;
  a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.components == 1);
  CHECK(a.propagation == HGP_PROPAGATE_CENTRE_VARIANCE);
  CHECK(a.mc_samples == 32);
}

TEST_CASE("a learned slowdown relaxes while everything is refused", "[daemon][admission]") {
  // A slow spell priced even the cheapest rollout out; with nothing admitted nothing is
  // measured, so the planning scale must return toward the calibration on its own.
  hgpd::CostTracker tracker(1, 1);
  for (int i = 0; i < 80; ++i) tracker.record(1, 10, 10, 1.0, i % 2 ? 4.0 : 6.0, kNow + i);
  const double slow = tracker.planning_scale(kNow + 80);
  CHECK(slow > 5.0);
  const int64_t second = 1000000000;
  CHECK(tracker.planning_scale(kNow + second) < slow);
  CHECK(tracker.planning_scale(kNow + 5 * second) < 1.1);
  CHECK(tracker.planning_scale(kNow + 5 * second) >= 1.0);
  // The next measurement continues from the relaxed value, not from the old slowdown.
  tracker.record(1, 10, 10, 1.0, 1.0, kNow + 5 * second);
  CHECK(tracker.time_scale() < 1.1);
}

TEST_CASE("an exact request is run as asked or refused but never degraded", "[daemon][admission]") {
  const hgpd::CostModel c = cost();
  hgpd::AdmissionInput in = input(c.rollout_s(100, 4, 256) * 1.01);
  in.exact = true;
  hgpd::Admission a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRun);
  CHECK(a.mc_samples == 256);
  CHECK(a.components == 4);
  CHECK(a.propagation == HGP_PROPAGATE_UNSCENTED);

  // A budget the plain request meets by degrading: the exact one is refused.
  in.budget_s = c.rollout_s(100, 4, 128);
  in.exact = false;
  CHECK(hgpd::admit(c, in).decision == hgpd::Admission::kDegraded);
  in.exact = true;
  a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRefuse);
  CHECK(a.mc_samples == 256);
  CHECK(a.components == 4);
  CHECK(std::string(a.message).find("exact") != std::string::npos);
}

TEST_CASE("a linearised request is priced at its own step and degraded without leaving it",
          "[daemon][admission][linearised]") {
  const hgpd::CostModel c = cost();
  REQUIRE(c.rollout_s(100, 4, 256, HGP_PROPAGATE_LINEARISED) < c.rollout_s(100, 4, 256, HGP_PROPAGATE_CENTRE_VARIANCE));
  // A budget the UT request needs to degrade for runs the linearised one as asked.
  hgpd::AdmissionInput in = input(c.rollout_s(100, 4, 256, HGP_PROPAGATE_LINEARISED) * 1.01);
  CHECK(hgpd::admit(c, in).decision == hgpd::Admission::kDegraded);
  in.propagation = HGP_PROPAGATE_LINEARISED;
  hgpd::Admission a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRun);
  CHECK(a.propagation == HGP_PROPAGATE_LINEARISED);
  CHECK(a.mc_samples == 256);
  CHECK(a.components == 4);
  CHECK(a.estimated_s == Approx(c.rollout_s(100, 4, 256, HGP_PROPAGATE_LINEARISED)));

  // Down the ladder from a linearised rung: samples to the floor, then components; never the UT.
  in.budget_s = c.rollout_s(100, 2, 32, HGP_PROPAGATE_LINEARISED);
  a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kDegraded);
  CHECK(a.propagation == HGP_PROPAGATE_LINEARISED);
  CHECK(a.mc_samples == 32);
  CHECK(a.components == 2);
  CHECK(std::string(a.message).find("propagation") == std::string::npos);  // unchanged: not named

  // Below the cheapest linearised rung: refused, and the message names the propagation.
  in.budget_s = c.rollout_s(100, 1, 32, HGP_PROPAGATE_LINEARISED) * 0.5;
  a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRefuse);
  CHECK(std::string(a.message).find("linearised") != std::string::npos);
}

TEST_CASE("an exact linearised request is run at its rung or refused", "[daemon][admission][linearised]") {
  const hgpd::CostModel c = cost();
  hgpd::AdmissionInput in = input(c.rollout_s(100, 4, 64, HGP_PROPAGATE_LINEARISED) * 1.01);
  in.mc_samples = 64;
  in.exact = true;
  in.propagation = HGP_PROPAGATE_LINEARISED;
  hgpd::Admission a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRun);
  CHECK(a.propagation == HGP_PROPAGATE_LINEARISED);
  CHECK(a.mc_samples == 64);
  CHECK(a.components == 4);
  // Priced as the UT, the same budget would not fit: the exact price is the linearised one.
  REQUIRE(c.rollout_s(100, 4, 64) > in.budget_s);

  in.budget_s = c.rollout_s(100, 4, 64, HGP_PROPAGATE_LINEARISED) * 0.9;
  a = hgpd::admit(c, in);
  CHECK(a.decision == hgpd::Admission::kRefuse);
  CHECK(a.propagation == HGP_PROPAGATE_LINEARISED);
  CHECK(a.mc_samples == 64);
  CHECK(std::string(a.message).find("exact") != std::string::npos);
  CHECK(std::string(a.message).find("linearised") != std::string::npos);
}
