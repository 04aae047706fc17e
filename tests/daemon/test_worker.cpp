// The serving path in-process (intake -> queue -> worker -> reply), on synthetic models
// through the real runtime: bit-for-bit equality with the library, the status of every
// kind of malformed request, no allocation after start, reload keeping the old model.
#include <catch2/catch.hpp>

#include <fstream>
#include <random>

#include "allocation_counter.hpp"
#include "clock.hpp"
#include "daemon_test_support.hpp"
#include "in_process_server.hpp"
#include "request_intake.hpp"
#include "wire.hpp"
#include "worker.hpp"

using hgpd::ResponseStatus;

namespace {

// Single requests: the replies decoded as rollout replies.
struct InProcessServer : hgpd_test::InProcessServer {
  using hgpd_test::InProcessServer::InProcessServer;
  std::vector<hgpd::RolloutResponse> replies() {
    std::vector<hgpd::RolloutResponse> out;
    for (auto& r : capture.take()) out.push_back(hgpd_test::read(r.bytes));
    return out;
  }
  hgpd::RolloutResponse one(const hgp::rollout_request_t& r) {
    submit(hgpd_test::encode(r));
    auto all = replies();
    REQUIRE(all.size() == 1);
    return all[0];
  }
};

// The reply equals the library's rollout of r on the served model, bit for bit (the
// server's limits: horizon 30, 4 components, 64 samples).
void check_same_as_library(const InProcessServer& server, const hgp::rollout_request_t& r,
                           const hgpd::RolloutResponse& reply) {
  const hgp_limits limits{30, 4, 64};
  hgpd_test::LibraryRollout lib(server.file.path, limits, r, 64, 4);
  REQUIRE(lib.status == HGP_OK);
  std::string why;
  const bool same = hgpd_test::same_bits(reply, lib, &why);
  INFO(why);
  CHECK(same);
}

}  // namespace

TEST_CASE("the worker's answer equals the in-process library rollout bit for bit", "[daemon][worker]") {
  InProcessServer server(hgpd_test::small_model());
  for (int64_t seed : {1, 2, 3}) {
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 25, seed);
    const hgpd::RolloutResponse reply = server.one(r);
    INFO(reply.message);
    REQUIRE(reply.status == ResponseStatus::kOk);
    CHECK(reply.request_id == 42);
    CHECK(reply.model_checksum == int64_t(server.checksum()));
    CHECK(reply.mc_samples == 64);
    CHECK(reply.max_components == 4);
    check_same_as_library(server, r, reply);
  }
}

TEST_CASE("a policy of horizon + 1 entries at --max-horizon is served as the library serves it", "[daemon][worker]") {
  InProcessServer server(hgpd_test::small_model());  // --max-horizon 30
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 30);
  r.policy_steps = 31;
  r.K.assign(31, r.K[0]);
  r.k.assign(31, r.k[0]);
  r.S.assign(31, r.S[0]);
  for (int t = 0; t < 31; ++t) r.k[size_t(t)][0] = 0.01 + 0.001 * t;
  const hgpd::RolloutResponse reply = server.one(r);
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  check_same_as_library(server, r, reply);
}

TEST_CASE("every kind of malformed request gets its status and the next good one is served", "[daemon][worker]") {
  InProcessServer server(hgpd_test::small_model());
  const hgp::rollout_request_t good = hgpd_test::good_request(2, 1, 10);
  std::mt19937_64 rng(11);

  struct Case {
    const char* what;
    std::vector<uint8_t> bytes;
    bool answered;
    ResponseStatus status;
  };
  std::vector<Case> cases;
  std::vector<uint8_t> random_bytes(300);
  for (uint8_t& b : random_bytes) b = uint8_t(rng());
  cases.push_back({"random bytes", random_bytes, false, ResponseStatus::kBadRequest});
  std::vector<uint8_t> fingerprint = hgpd_test::encode(good);
  fingerprint[0] ^= 1;
  cases.push_back({"wrong fingerprint", fingerprint, true, ResponseStatus::kBadRequest});
  hgp::rollout_request_t r = good;
  r.horizon = 31;
  cases.push_back({"horizon over the limit", hgpd_test::encode(r), true, ResponseStatus::kBadRequest});
  // policy_steps (after the header, sizes, x0 and initial_mode) set to 2e9, arrays absent:
  // the generated decode would try to allocate 2e9 vectors.
  std::vector<uint8_t> huge_count = hgpd_test::encode(good);
  const size_t policy_steps_at = 8 + 8 + 8 + 4 + good.reply_channel.size() + 1 + 12 + 8 * 6 + 4;
  hgpd::store_be32(huge_count.data() + policy_steps_at, 2000000000u);
  cases.push_back({"count over the limit", huge_count, true, ResponseStatus::kBadRequest});
  r = good;
  r.mc_samples = 65;
  cases.push_back({"mc samples over the limit", hgpd_test::encode(r), true, ResponseStatus::kBadRequest});
  r = good;
  r.x0_mean[0] = std::nan("");
  cases.push_back({"NaN", hgpd_test::encode(r), true, ResponseStatus::kBadRequest});
  r = good;
  r.S[0][0][0] = INFINITY;
  cases.push_back({"Inf", hgpd_test::encode(r), true, ResponseStatus::kBadRequest});
  r = good;
  r.x0_cov = {{1, 2}, {2, 1}};
  cases.push_back({"non-PD covariance", hgpd_test::encode(r), true, ResponseStatus::kBadRequest});
  r = hgpd_test::good_request(3, 1, 10);
  cases.push_back({"dimension mismatch", hgpd_test::encode(r), true, ResponseStatus::kModelMismatch});
  r = good;
  r.initial_mode = 3;
  cases.push_back({"initial mode of no mode", hgpd_test::encode(r), true, ResponseStatus::kModelMismatch});
  std::vector<uint8_t> truncated = hgpd_test::encode(good);
  truncated.resize(truncated.size() - 9);
  cases.push_back({"truncated", truncated, true, ResponseStatus::kBadRequest});

  for (const Case& c : cases) {
    INFO(c.what);
    const int64_t dropped = server.stats.dropped_unanswerable.load();
    server.submit(c.bytes);
    auto replies = server.replies();
    if (c.answered) {
      REQUIRE(replies.size() == 1);
      CHECK(replies[0].status == c.status);
      CHECK(replies[0].request_id == 42);
      CHECK(replies[0].n_steps() == 0);
      CHECK_FALSE(replies[0].message.empty());
    } else {
      CHECK(replies.empty());
      CHECK(server.stats.dropped_unanswerable.load() == dropped + 1);
    }
    const hgpd::RolloutResponse next = server.one(good);
    CHECK(next.status == ResponseStatus::kOk);
    CHECK(next.n_steps() == 11);
  }
  CHECK(server.stats.rejected.load() == int64_t(cases.size()) - 1);
  CHECK(server.stats.served.load() == int64_t(cases.size()));
}

TEST_CASE("sequence numbers count every reply, 1, 2, 3, ...", "[daemon][worker]") {
  InProcessServer server(hgpd_test::small_model());
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 5);
  for (int i = 1; i <= 5; ++i) {
    r.request_id = 1000 + i;
    const hgpd::RolloutResponse reply = server.one(r);
    CHECK(reply.sequence == i);
    CHECK(reply.request_id == 1000 + i);
  }
}

TEST_CASE("the worker loop allocates nothing after start", "[daemon][worker][alloc]") {
  InProcessServer server(hgpd_test::small_model());
  hgpd_test::CountingSink counting;
  // A worker publishing into fixed memory, so the sink does not count as the worker's.
  hgpd::WorkerOptions options;
  hgpd::Worker worker(options, server.holder.get()->request_limits(), &server.holder, &counting,
                      &server.stats);
  hgpd::RequestIntake intake(&server.holder, server.queue.get(), &counting, &server.stats);
  std::vector<std::vector<uint8_t>> requests;
  for (int i = 0; i < 8; ++i) {
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10 + i, i);
    if (i == 5) r.x0_cov = {{1, 2}, {2, 1}};  // a refusal path too
    if (i == 6) r.horizon = 500;              // and one from the intake
    requests.push_back(hgpd_test::encode(r));
  }
  auto serve_all = [&] {
    for (const auto& bytes : requests) {
      intake.on_message(bytes.data(), bytes.size(), hgpd::monotonic_ns());
      while (hgpd::RequestSlot* slot = server.queue->depth() > 0 ? server.queue->pop() : nullptr) {
        worker.serve(*slot);
        server.queue->recycle(slot);
      }
    }
  };
  serve_all();  // warm-up: first-touch of lazily initialised statics
  long allocations = 0;
  {
    hgp_test::CountAllocations counter;
    serve_all();
    allocations = counter.count();
  }
  CHECK(counting.count == 16);
  CHECK(allocations == 0);
  // Sanity: the counter does see allocations.
  {
    hgp_test::CountAllocations counter;
    std::vector<int> v(10);
    CHECK(counter.count() >= 1);
  }
}

TEST_CASE("a corrupted model file is refused on reload and the old model keeps serving", "[daemon][worker][reload]") {
  InProcessServer server(hgpd_test::small_model(1));
  const uint32_t old_checksum = server.checksum();
  const hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);

  // Corrupt the file in place: flip a byte in the middle (checksummed section).
  {
    std::fstream f(server.file.path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    const std::streamoff size = f.tellg();
    f.seekp(size / 2);
    char byte = 0;
    f.seekg(size / 2);
    f.read(&byte, 1);
    byte = char(byte ^ 0x5a);
    f.seekp(size / 2);
    f.write(&byte, 1);
  }
  std::string error;
  CHECK_FALSE(hgpd::ServingModel::load(server.file.path, server.limits, &error));
  CHECK_FALSE(error.empty());
  hgpd::RolloutResponse reply = server.one(r);
  CHECK(reply.status == ResponseStatus::kOk);
  CHECK(reply.model_checksum == int64_t(old_checksum));

  // A good new model swaps in; replies then name it.
  REQUIRE(hgpd_test::save(hgpd_test::small_model(2), server.file.path));
  auto next = hgpd::ServingModel::load(server.file.path, server.limits, &error);
  REQUIRE(next);
  server.holder.set(next);
  reply = server.one(r);
  CHECK(reply.status == ResponseStatus::kOk);
  CHECK(reply.model_checksum == int64_t(next->info().checksum));
  CHECK(reply.model_checksum != int64_t(old_checksum));
}

TEST_CASE("a deadline that cannot be met is refused or degraded, never silently late", "[daemon][worker][deadline]") {
  InProcessServer server(hgpd_test::small_model(), 30, 1024);
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 30);
  r.deadline_us = 1;
  hgpd::RolloutResponse reply = server.one(r);
  CHECK(reply.status == ResponseStatus::kOverloaded);
  CHECK(reply.message.find("deadline") != std::string::npos);

  // Enough time at the lowest sample count but not at the full one (after publishing and
  // the delivery margin).
  const hgpd::CostModel& cost = server.holder.get()->cost();
  const double floor_s = cost.rollout_s(30, 3, 8), full_s = cost.rollout_s(30, 3, 1024);
  const double margin_s = double(hgpd::WorkerOptions().delivery_margin_us) * 1e-6;
  INFO("floor " << floor_s * 1e6 << " us, full " << full_s * 1e6 << " us");
  if (full_s > 4 * floor_s) {
    r.deadline_us = int32_t((2 * floor_s + cost.publish_s(100000) + margin_s) * 1e6) + 1;
    reply = server.one(r);
    CHECK((reply.status == ResponseStatus::kDegraded ||
           reply.status == ResponseStatus::kDeadlineTruncated));
    CHECK(reply.mc_samples < 1024);
  }
}

TEST_CASE("a full queue answers overloaded at once and nothing waits beyond it", "[daemon][worker][queue]") {
  InProcessServer server(hgpd_test::small_model());
  const std::vector<uint8_t> bytes = hgpd_test::encode(hgpd_test::good_request(2, 1, 10));
  for (int i = 0; i < server.queue->capacity() + 2; ++i)  // nobody serves meanwhile
    server.intake->on_message(bytes.data(), bytes.size(), hgpd::monotonic_ns());
  auto refusals = server.replies();
  REQUIRE(refusals.size() == 2);
  for (const auto& r : refusals) {
    CHECK(r.status == ResponseStatus::kOverloaded);
    CHECK(r.message.find("queue full") != std::string::npos);
  }
  CHECK(server.queue->depth() == server.queue->capacity());
  CHECK(server.stats.overloaded.load() == 2);
  server.submit({});  // an empty message: dropped, then the queued ones are served
  CHECK(server.replies().size() == size_t(server.queue->capacity()));
}

TEST_CASE("served rollouts teach the cost tracker the load and the occupancy", "[daemon][worker][deadline]") {
  InProcessServer server(hgpd_test::small_model(), 30, 1024);
  const hgpd::CostTracker& tracker = server.holder.get()->tracker();
  const int cap = server.holder.get()->request_limits().max_components;
  const double occupancy_before = tracker.occupancy(cap);
  CHECK(tracker.time_scale() == 1.0);
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 30);
  for (int i = 0; i < 5; ++i) {
    r.request_id = 100 + i;
    REQUIRE(server.one(r).status == ResponseStatus::kOk);
  }
  CHECK(tracker.time_scale() != 1.0);  // five measured rollouts moved it
  CHECK(tracker.time_scale() > 0);
  CHECK(tracker.occupancy(cap) >= 1.0);
  CHECK(tracker.occupancy(cap) <= occupancy_before);
}

// ---- Issue 16 ----

TEST_CASE("a request too large to reassemble is answered from its first fragment", "[daemon][worker][oversized]") {
  // 47f312b dropped it unanswered ("no reply ... is hgpd running?").
  InProcessServer server(hgpd_test::small_model(), 30, 64);
  const size_t limit = hgpd::max_request_bytes(server.holder.get()->request_limits());
  // An arm-sized request (n_x 14, n_u 7) to the 2-D model; the receiver gets its start only.
  hgp::rollout_request_t arm = hgpd_test::good_request(14, 7, 150);
  arm.request_id = 41;
  const std::vector<uint8_t> whole = hgpd_test::encode(arm);
  REQUIRE(whole.size() > limit);
  server.intake->on_oversized(whole.data(), 1400, whole.size(), hgpd::monotonic_ns());
  std::vector<hgpd::RolloutResponse> replies = server.replies();
  REQUIRE(replies.size() == 1);
  CHECK(replies[0].request_id == 41);
  CHECK(replies[0].status == ResponseStatus::kModelMismatch);
  CHECK_THAT(replies[0].message, Catch::Contains("request of " + std::to_string(whole.size()) + " bytes exceeds " +
                                                 std::to_string(limit)) &&
                                     Catch::Contains("n_x = 14"));
  // The model's own dimensions but a horizon past --max-horizon (30 here).
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 30);
  r.horizon = 5000;
  r.policy_steps = 5000;
  r.K.assign(5000, r.K[0]);
  r.k.assign(5000, r.k[0]);
  r.S.assign(5000, r.S[0]);
  r.request_id = 42;
  const std::vector<uint8_t> long_one = hgpd_test::encode(r);
  REQUIRE(long_one.size() > limit);
  server.intake->on_oversized(long_one.data(), 1400, long_one.size(), hgpd::monotonic_ns());
  replies = server.replies();
  REQUIRE(replies.size() == 1);
  CHECK(replies[0].request_id == 42);
  CHECK(replies[0].status == ResponseStatus::kBadRequest);
  CHECK_THAT(replies[0].message, Catch::Contains("exceeds") && Catch::Contains("horizon 5000 outside 1..30"));
  // A start too short to hold the reply channel cannot be answered: counted, not sent.
  const int64_t dropped = server.stats.dropped_unanswerable.load();
  server.intake->on_oversized(long_one.data(), 20, long_one.size(), hgpd::monotonic_ns());
  CHECK(server.replies().empty());
  CHECK(server.stats.dropped_unanswerable.load() == dropped + 1);
}

TEST_CASE("a reply channel that is one of hgp's own gets no reply", "[daemon][worker][channels]") {
  // 47f312b published the response on HGP_STATUS (a status listener then read garbage).
  InProcessServer server(hgpd_test::small_model());
  for (const char* channel : {"HGP_STATUS", "HGP_ROLLOUT_REQUEST", "HGP_ROBOT_STATE", "HGPD_RECEIVER_PROBE"}) {
    INFO(channel);
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
    r.reply_channel = channel;
    server.submit(hgpd_test::encode(r));
    CHECK(server.capture.take().empty());
  }
  CHECK(server.stats.dropped_unanswerable.load() == 4);
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.reply_channel = "HGP_STATUS_MINE";  // only the exact names are reserved
  CHECK(server.one(r).status == ResponseStatus::kOk);
}

TEST_CASE("a reply channel that is the daemon's configured request or status channel gets no reply",
          "[daemon][worker][channels]") {
  InProcessServer server(hgpd_test::small_model());
  server.intake->set_own_channels("ROBOT1_REQ", "ROBOT1_STATUS");
  for (const char* channel : {"ROBOT1_REQ", "ROBOT1_STATUS"}) {
    INFO(channel);
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
    r.reply_channel = channel;
    server.submit(hgpd_test::encode(r));
    CHECK(server.capture.take().empty());
  }
  CHECK(server.stats.reject_count(hgpd::RejectReason::kReservedChannel) == 2);
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.reply_channel = "ROBOT2_REPLY";
  CHECK(server.one(r).status == ResponseStatus::kOk);
}

TEST_CASE("UT parameters out of range are refused naming the parameter and its range", "[daemon][worker][ut]") {
  InProcessServer server(hgpd_test::small_model());
  struct Case {
    double alpha, beta, kappa;
    const char* message;
  };
  // 47f312b: ut_beta -1e100 gave INTERNAL_ERROR, the others a generic BAD_REQUEST.
  for (const Case& c : {Case{1, -1e100, 0, "ut_beta -1e+100 outside [0, 10]"},
                        Case{1e-300, 0, 0, "ut_alpha 1e-300 outside [0.0001, 1] (0 selects the defaults)"},
                        Case{1, 0, -3, "ut_kappa -3 outside [-2.999, 100] (n + kappa > 0, n = n_x + n_u = 3)"}}) {
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
    r.ut_alpha = c.alpha;
    r.ut_beta = c.beta;
    r.ut_kappa = c.kappa;
    const hgpd::RolloutResponse reply = server.one(r);
    CHECK(reply.status == ResponseStatus::kBadRequest);
    CHECK_THAT(reply.message, Catch::Contains(c.message));
  }
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.ut_alpha = 1e-3, r.ut_beta = 2, r.ut_kappa = 0;  // van der Merwe's values are in range
  CHECK(server.one(r).status == ResponseStatus::kOk);
}

TEST_CASE("a load checks dimensions before calibrating, and calibration is bounded and cancellable",
          "[daemon][worker][load]") {
  hgpd_test::TempFile file("worker_load_control.hgp");
  REQUIRE(hgpd_test::save(hgpd_test::small_model(), file.path));
  hgpd::ServingLimits limits;
  limits.max_horizon = 30;
  limits.mc_samples = 64;
  std::string error;
  // A zero calibration budget fails any calibration, so reaching the dimension message
  // shows the check ran first (47f312b calibrated, then refused).
  hgpd::LoadControl control;
  control.calibration_budget_s = 0;
  control.required_n_x = 3;
  control.required_n_u = 1;
  CHECK_FALSE(hgpd::ServingModel::load(file.path, limits, control, &error));
  CHECK_THAT(error, Catch::Contains("dimensions changed (n_x 3 -> 2, n_u 1 -> 1)"));
  control.required_n_x = 2;
  CHECK_FALSE(hgpd::ServingModel::load(file.path, limits, control, &error));
  CHECK_THAT(error, Catch::Contains("cost calibration gave up after 0 s"));
  std::atomic<bool> cancel{true};
  control = hgpd::LoadControl();
  control.cancel = &cancel;
  CHECK_FALSE(hgpd::ServingModel::load(file.path, limits, control, &error));
  CHECK_THAT(error, Catch::Contains("cost calibration interrupted"));
  cancel = false;
  CHECK(hgpd::ServingModel::load(file.path, limits, control, &error));
}
