// Batch requests (rollout_batch_request_t) in-process, intake -> queue -> worker -> reply:
// cost and moments replies equal the library's hgp_rollout_batch bit for bit and carry
// the rung and the masses; a 64-candidate cost reply stays under 8 KB; an exact request
// the deadline cannot take is refused, not degraded; every truncation of a batch request
// is refused with a reply; the single request type is still served beside it; the
// propagation asked for (version 2) is the one served, and version-1 requests still are.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <thread>

#include "allocation_counter.hpp"
#include "batch_response.hpp"
#include "clock.hpp"
#include "daemon_test_support.hpp"
#include "in_process_server.hpp"
#include "batch_test_support.hpp"
#include "request_intake.hpp"
#include "worker.hpp"

using hgpd::ResponseStatus;

namespace {

// Batch requests: submit returns the replies, one() decodes the only one as a batch reply.
struct BatchServer : hgpd_test::InProcessServer {
  explicit BatchServer(const hgp::ModelSpec& spec, int workers = 1) : InProcessServer(spec, 30, 64, workers) {}
  std::vector<hgpd_test::CapturingSink::Reply> submit(const std::vector<uint8_t>& bytes) {
    InProcessServer::submit(bytes);
    return capture.take();
  }
  hgpd::BatchResponse one(const hgp::rollout_batch_request_t& r, size_t* bytes = nullptr) {
    std::vector<uint8_t> wire(size_t(r.getEncodedSize()));
    r.encode(wire.data(), 0, int(wire.size()));
    auto replies = submit(wire);
    REQUIRE(replies.size() == 1);
    hgpd::BatchResponse out;
    std::string error;
    INFO(error);
    REQUIRE(hgpd::read_batch_response(replies[0].bytes.data(), replies[0].bytes.size(), &out, &error));
    if (bytes) *bytes = replies[0].bytes.size();
    return out;
  }
};

// The same batch through the library, in memory of its own.
struct LibraryBatch {
  LibraryBatch(const std::string& path, const hgp::rollout_batch_request_t& r) {
    char error[256];
    REQUIRE(hgp_model_load_file(path.c_str(), &model, error, sizeof(error)) == HGP_OK);
    const hgp_limits limits{30, 4, 64};
    REQUIRE(hgp_workspace_new(model, &limits, &workspace) == HGP_OK);
    const int n = r.n_candidates;
    x0_mean = r.x0_mean;
    x0_cov = {r.x0_cov[0][0], r.x0_cov[0][1], r.x0_cov[1][0], r.x0_cov[1][1]};
    for (int c = 0; c < n; ++c) {
      K.push_back({r.K[size_t(c)][0][0][0], r.K[size_t(c)][0][0][1]});
      k.push_back({r.k[size_t(c)][0][0]});
    }
    S = {r.S[0][0][0]};
    for (int c = 0; c < n; ++c) policies.push_back(hgp_policy{1, K[size_t(c)].data(), k[size_t(c)].data(), S.data(), nullptr, nullptr});
    hgp_batch_request b{};
    hgp_rollout_request_init(&b.base);
    b.base.horizon = r.horizon;
    b.base.x0_mean = x0_mean.data();
    b.base.x0_cov = x0_cov.data();
    b.base.initial_mode = r.initial_mode;
    b.base.seed = uint64_t(r.seed);
    b.base.mc_samples = r.mc_samples;  // 0: the workspace's limit, as hgpd's default
    b.base.max_segments = r.max_components;
    b.base.variance_at_centre = r.propagation;
    b.n_candidates = n;
    b.policies = policies.data();
    x_target = {r.x_target[0][0], r.x_target[0][1]};
    x_weight = {r.x_weight[0][0], r.x_weight[0][1], r.x_weight[1][0], r.x_weight[1][1]};
    u_weight = {r.u_weight[0][0]};
    cost = hgp_cost{r.cost_kind, 1, x_target.data(), x_weight.data(), nullptr, u_weight.data()};
    b.cost = &cost;
    const size_t cb = hgp_cost_summary_size(r.horizon), mb = hgp_moments_size(2, 3, r.horizon);
    memory.resize(size_t(n) * (cb + mb) / 8);
    costs.resize(size_t(n));
    moments.resize(size_t(n));
    stats.resize(size_t(n));
    for (int c = 0; c < n; ++c) {
      hgp_cost_summary_bind(&costs[size_t(c)], r.horizon, memory.data() + size_t(c) * (cb / 8), cb);
      hgp_moments_bind(&moments[size_t(c)], 2, 3, r.horizon, memory.data() + size_t(n) * (cb / 8) + size_t(c) * (mb / 8), mb);
    }
    status = hgp_rollout_batch(model, workspace, &b, nullptr, moments.data(), costs.data(), stats.data());
  }
  ~LibraryBatch() {
    hgp_workspace_free(workspace);
    hgp_model_free(model);
  }
  hgp_model* model = nullptr;
  hgp_workspace* workspace = nullptr;
  hgp_status status = HGP_ERR_NULL_ARGUMENT;
  std::vector<double> x0_mean, x0_cov, S, x_target, x_weight, u_weight, memory;
  std::vector<std::vector<double>> K, k;
  std::vector<hgp_policy> policies;
  hgp_cost cost{};
  std::vector<hgp_cost_summary> costs;
  std::vector<hgp_moments> moments;
  std::vector<hgp_batch_stats> stats;
};

bool same_double(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// `steps` policy entries with one gain per candidate: S repeated and each candidate's offset
// ramping by 0.002 a step from its own.
void ramp_offsets(hgp::rollout_batch_request_t* r, int steps) {
  r->policy_steps = steps;
  r->S.assign(size_t(steps), r->S[0]);
  for (auto& offsets : r->k) {
    const double base = offsets[0][0];
    offsets.assign(size_t(steps), {0.0});
    for (int t = 0; t < steps; ++t) offsets[size_t(t)][0] = base + 0.002 * t;
  }
}

// The reply's per-candidate costs (totals and, over n_steps, per step) and dropped masses are
// the library batch's bit for bit.
void check_costs_are_the_librarys(const hgpd::BatchResponse& reply, const LibraryBatch& lib, int n_candidates,
                                  int n_steps) {
  for (int c = 0; c < n_candidates; ++c) {
    CHECK(same_double(reply.cost_mean[size_t(c)], lib.costs[size_t(c)].total_mean));
    CHECK(same_double(reply.cost_sd[size_t(c)], lib.costs[size_t(c)].total_sd));
    CHECK(same_double(reply.mass_pruned[size_t(c)], lib.stats[size_t(c)].rollout.mass_pruned));
    CHECK(same_double(reply.mass_not_in_table[size_t(c)], lib.stats[size_t(c)].rollout.mass_not_in_table));
    for (int t = 0; t < n_steps; ++t)
      CHECK(same_double(reply.step_cost_mean[size_t(c) * n_steps + size_t(t)], lib.costs[size_t(c)].step_mean[t]));
  }
}

}  // namespace

TEST_CASE("a batch cost reply equals the library's batch bit for bit", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(5, 20, hgp::rollout_batch_request_t::REPLY_COST);
  r.cost_per_step = 1;
  const hgpd::BatchResponse reply = server.one(r);
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  CHECK(reply.request_id == 77);
  CHECK(reply.n_candidates == 5);
  CHECK(reply.mc_samples == 64);  // the rung that served it
  CHECK(reply.max_components == 4);
  CHECK(reply.variance_at_centre == 0);
  CHECK(reply.paced_from_step == 0);
  REQUIRE(reply.n_cost_steps == 21);
  LibraryBatch lib(server.file.path, r);
  REQUIRE(lib.status == HGP_OK);
  check_costs_are_the_librarys(reply, lib, 5, 21);
  for (int c = 0; c < 5; ++c) CHECK(reply.initial_mode[size_t(c)] == 0);
  CHECK(reply.cost_mean[0] != reply.cost_mean[4]);
}

TEST_CASE("a batch moments reply equals the library's moments", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  const hgp::rollout_batch_request_t r = hgpd_test::batch_request(3, 15, hgp::rollout_batch_request_t::REPLY_MOMENTS);
  const hgpd::BatchResponse reply = server.one(r);
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  REQUIRE(reply.n_steps == 16);
  REQUIRE(reply.n_x == 2);
  REQUIRE(reply.n_modes == 3);
  CHECK(reply.cost_mean.empty());
  LibraryBatch lib(server.file.path, r);
  REQUIRE(lib.status == HGP_OK);
  for (int c = 0; c < 3; ++c)
    for (int t = 0; t < 16; ++t) {
      for (int i = 0; i < 2; ++i)
        CHECK(same_double(reply.mean[(size_t(c) * 16 + size_t(t)) * 2 + size_t(i)], lib.moments[size_t(c)].mean[t * 2 + i]));
      for (int i = 0; i < 4; ++i)
        CHECK(same_double(reply.cov[(size_t(c) * 16 + size_t(t)) * 4 + size_t(i)], lib.moments[size_t(c)].cov[t * 4 + i]));
      for (int j = 0; j < 3; ++j)
        CHECK(same_double(reply.mode_prob[(size_t(c) * 16 + size_t(t)) * 3 + size_t(j)],
                          lib.moments[size_t(c)].mode_prob[t * 3 + j]));
    }
}

TEST_CASE("a 64-candidate cost reply is under 8 KB", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  const hgp::rollout_batch_request_t r = hgpd_test::batch_request(64, 30, hgp::rollout_batch_request_t::REPLY_COST);
  size_t bytes = 0;
  const hgpd::BatchResponse reply = server.one(r, &bytes);
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  CHECK(reply.n_candidates == 64);
  CHECK(bytes <= 8192);
}

namespace {

// A batch asking for `propagation` whose deadline fits the cheapest rung but not the
// asked-for one (priced by the calibrated cost model, so no timing decides the outcome):
// refused at once when exact; degraded (within its propagation's ladder) when not; with
// room, served exactly at the asked-for rung.
void check_exact_refused_where_plain_degraded(int8_t propagation) {
  BatchServer server(hgpd_test::small_model());
  const hgpd::CostModel& cost = server.holder.get()->cost();
  const bool linearised = propagation == hgp::rollout_batch_request_t::PROPAGATE_LINEARISED;
  const hgp_propagation asked = linearised ? HGP_PROPAGATE_LINEARISED : HGP_PROPAGATE_UNSCENTED;
  // The UT's ladder ends at the centre-point variance; the linearised one stays linearised.
  const hgp_propagation cheapest = linearised ? HGP_PROPAGATE_LINEARISED : HGP_PROPAGATE_CENTRE_VARIANCE;
  if (linearised) REQUIRE(cost.per_step_linearised_s > 0);  // calibrated, not the UT's price
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(8, 30, hgp::rollout_batch_request_t::REPLY_COST);
  r.propagation = propagation;
  const double full_s = 8 * cost.rollout_s(30, 3, 64, asked);
  const double cheap_s = 8 * cost.rollout_s(30, 1, 8, cheapest);
  INFO("full " << full_s * 1e6 << " us, cheapest " << cheap_s * 1e6 << " us");
  REQUIRE(full_s > 3 * cheap_s);
  r.deadline_us = int32_t(1000 + 0.5 * full_s * 1e6);  // the worker's 1 ms delivery margin first
  r.exact = 1;
  const hgpd::BatchResponse exact = server.one(r);
  INFO(exact.message);
  CHECK(exact.status == ResponseStatus::kOverloaded);
  CHECK(exact.n_candidates == 0);
  CHECK(exact.variance_at_centre == asked);  // the rung asked for
  CHECK_THAT(exact.message, Catch::Contains("exact"));
  if (linearised) CHECK_THAT(exact.message, Catch::Contains("linearised"));
  r.exact = 0;
  const hgpd::BatchResponse plain = server.one(r);
  INFO(plain.message);
  CHECK((plain.status == ResponseStatus::kDegraded || plain.status == ResponseStatus::kDeadlineTruncated));
  if (linearised) CHECK(plain.variance_at_centre == HGP_PROPAGATE_LINEARISED);  // never back to the UT
  CHECK((plain.mc_samples < 64 || plain.variance_at_centre != asked || plain.max_components < 4));
  r.exact = 1;
  r.deadline_us = 0;
  const hgpd::BatchResponse room = server.one(r);
  INFO(room.message);
  CHECK(room.status == ResponseStatus::kOk);
  CHECK(room.variance_at_centre == asked);
  CHECK(room.mc_samples == 64);
}

}  // namespace

TEST_CASE("an exact batch is refused where a plain one is degraded", "[daemon][batch][exact]") {
  check_exact_refused_where_plain_degraded(hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED);
}

TEST_CASE("every truncation and bad count of a batch request is answered, and old requests still are", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(3, 10, hgp::rollout_batch_request_t::REPLY_COST);
  std::vector<uint8_t> wire(size_t(r.getEncodedSize()));
  r.encode(wire.data(), 0, int(wire.size()));
  // Every prefix that still holds the reply channel gets a bad-request reply, never a crash.
  for (size_t cut = 60; cut < wire.size(); cut += 7) {
    const std::vector<uint8_t> part(wire.begin(), wire.begin() + long(cut));
    auto replies = server.submit(part);
    INFO("cut at " << cut);
    REQUIRE(replies.size() == 1);
    hgpd::BatchResponse reply;
    std::string error;
    REQUIRE(hgpd::read_batch_response(replies[0].bytes.data(), replies[0].bytes.size(), &reply, &error));
    CHECK(reply.request_id == 77);
    CHECK(reply.status == ResponseStatus::kBadRequest);
    CHECK(reply.n_candidates == 0);
  }
  struct Case {
    const char* what;
    hgp::rollout_batch_request_t request;
  };
  std::vector<Case> cases;
  auto with = [&](const char* what, auto change) {
    hgp::rollout_batch_request_t c = r;
    change(c);
    cases.push_back({what, c});
  };
  with("version 1 in version 2's layout", [](hgp::rollout_batch_request_t& c) { c.version = 1; });
  with("version 3", [](hgp::rollout_batch_request_t& c) { c.version = 3; });
  with("propagation 3", [](hgp::rollout_batch_request_t& c) { c.propagation = 3; });
  with("propagation -1", [](hgp::rollout_batch_request_t& c) { c.propagation = -1; });
  with("reply mode 0", [](hgp::rollout_batch_request_t& c) { c.reply_mode = 0; });
  with("cost kind 3", [](hgp::rollout_batch_request_t& c) { c.cost_kind = 3; });
  with("exact 2", [](hgp::rollout_batch_request_t& c) { c.exact = 2; });
  with("NaN target", [](hgp::rollout_batch_request_t& c) { c.x_target[0][1] = std::nan(""); });
  with("weight not PSD", [](hgp::rollout_batch_request_t& c) { c.x_weight[0][0] = -1; });
  with("saturating with an action weight", [](hgp::rollout_batch_request_t& c) {
    c.cost_kind = hgp::rollout_batch_request_t::COST_SATURATING;
  });
  with("targets neither 1 nor horizon + 1", [](hgp::rollout_batch_request_t& c) {
    c.n_targets = 2;
    c.x_target.assign(2, {0.0, 0.0});
  });
  with("initial mode -3", [](hgp::rollout_batch_request_t& c) { c.initial_mode = -3; });
  with("64 candidates with moments", [](hgp::rollout_batch_request_t& c) {
    c = hgpd_test::batch_request(64, 10, hgp::rollout_batch_request_t::REPLY_MOMENTS);
  });
  with("gain steps 2 of 1", [](hgp::rollout_batch_request_t& c) {
    c.gain_steps = 2;
    for (auto& gains : c.K) gains.assign(2, gains[0]);
  });
  for (const Case& c : cases) {
    INFO(c.what);
    const hgpd::BatchResponse reply = [&]() {
      std::vector<uint8_t> bytes(size_t(c.request.getEncodedSize()));
      c.request.encode(bytes.data(), 0, int(bytes.size()));
      auto replies = server.submit(bytes);
      REQUIRE(replies.size() == 1);
      hgpd::BatchResponse out;
      std::string error;
      REQUIRE(hgpd::read_batch_response(replies[0].bytes.data(), replies[0].bytes.size(), &out, &error));
      return out;
    }();
    INFO(reply.message);
    CHECK((reply.status == ResponseStatus::kBadRequest || reply.status == ResponseStatus::kModelMismatch));
  }
  // Initial mode from the guard (-2) is served and reports the mode taken.
  r.initial_mode = -2;
  const hgpd::BatchResponse guard = server.one(r);
  INFO(guard.message);
  REQUIRE(guard.status == ResponseStatus::kOk);
  CHECK(guard.initial_mode[0] >= 0);
  // Today's request type beside it.
  auto replies = server.submit(hgpd_test::encode(hgpd_test::good_request(2, 1, 10)));
  REQUIRE(replies.size() == 1);
  CHECK(hgpd_test::read(replies[0].bytes).status == ResponseStatus::kOk);
}

TEST_CASE("one gain per candidate serves as that gain repeated at every step", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(4, 20, hgp::rollout_batch_request_t::REPLY_COST);
  ramp_offsets(&r, 20);
  hgp::rollout_batch_request_t expanded = r;
  expanded.gain_steps = 20;
  for (auto& gains : expanded.K) gains.assign(20, gains[0]);
  const hgpd::BatchResponse one = server.one(r), full = server.one(expanded);
  INFO(one.message << " / " << full.message);
  REQUIRE(one.status == ResponseStatus::kOk);
  REQUIRE(full.status == ResponseStatus::kOk);
  REQUIRE(one.n_candidates == 4);
  for (int c = 0; c < 4; ++c) CHECK(same_double(one.cost_mean[size_t(c)], full.cost_mean[size_t(c)]));
  CHECK(one.cost_mean[0] != one.cost_mean[3]);
}

TEST_CASE("a batch policy of horizon + 1 entries at --max-horizon costs what its first horizon entries do",
          "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());  // --max-horizon 30
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(4, 30, hgp::rollout_batch_request_t::REPLY_COST);
  ramp_offsets(&r, 31);  // one gain per candidate, expanded to 31 steps
  hgp::rollout_batch_request_t horizon_entries = r;
  horizon_entries.policy_steps = 30;
  horizon_entries.S.pop_back();
  for (auto& offsets : horizon_entries.k) offsets.pop_back();
  const hgpd::BatchResponse longer = server.one(r), exact = server.one(horizon_entries);
  INFO(longer.message << " / " << exact.message);
  REQUIRE(longer.status == ResponseStatus::kOk);
  REQUIRE(exact.status == ResponseStatus::kOk);
  REQUIRE(longer.n_candidates == 4);
  for (int c = 0; c < 4; ++c) CHECK(same_double(longer.cost_mean[size_t(c)], exact.cost_mean[size_t(c)]));
}

TEST_CASE("a batch spread over two workers gives the same bits as the library", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model(), 2);
  std::vector<std::thread> threads;
  threads.emplace_back([&]() { server.worker->run(server.queue.get()); });
  threads.emplace_back([&]() { server.helpers[0]->run(server.queue.get()); });
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(24, 30, hgp::rollout_batch_request_t::REPLY_COST);
  r.cost_per_step = 1;
  std::vector<uint8_t> wire(size_t(r.getEncodedSize()));
  r.encode(wire.data(), 0, int(wire.size()));
  std::vector<hgpd_test::CapturingSink::Reply> replies;
  for (int round = 0; round < 3; ++round) {  // the same batch three times: the same bits
    server.intake->on_message(wire.data(), wire.size(), hgpd::monotonic_ns());
    std::vector<hgpd_test::CapturingSink::Reply> got;
    for (int i = 0; i < 60000 && got.empty(); ++i) {  // waits for the reply, up to a minute
      got = server.capture.take();
      if (got.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    REQUIRE(got.size() == 1);
    replies.push_back(got[0]);
  }
  server.queue->close();
  for (std::thread& t : threads) t.join();
  LibraryBatch lib(server.file.path, r);
  REQUIRE(lib.status == HGP_OK);
  for (const auto& bytes : replies) {
    hgpd::BatchResponse reply;
    std::string error;
    REQUIRE(hgpd::read_batch_response(bytes.bytes.data(), bytes.bytes.size(), &reply, &error));
    INFO(reply.message);
    REQUIRE(reply.status == ResponseStatus::kOk);
    REQUIRE(reply.n_candidates == 24);
    for (int c = 0; c < 24; ++c) {
      CHECK(same_double(reply.cost_mean[size_t(c)], lib.costs[size_t(c)].total_mean));
      CHECK(same_double(reply.mass_pruned[size_t(c)], lib.stats[size_t(c)].rollout.mass_pruned));
      for (int t = 0; t <= 30; ++t)
        CHECK(same_double(reply.step_cost_mean[size_t(c) * 31 + size_t(t)], lib.costs[size_t(c)].step_mean[t]));
    }
  }
}

TEST_CASE("serving batch requests allocates nothing after start", "[daemon][batch][alloc]") {
  BatchServer server(hgpd_test::small_model());
  hgpd_test::CountingSink counting;
  hgpd::WorkerOptions options;
  hgpd::Worker worker(options, server.holder.get()->request_limits(), &server.holder, &counting, &server.stats);
  hgpd::RequestIntake intake(&server.holder, server.queue.get(), &counting, &server.stats);
  std::vector<std::vector<uint8_t>> requests;
  for (int i = 0; i < 6; ++i) {
    hgp::rollout_batch_request_t r = hgpd_test::batch_request(8 + i, 10 + i,
                                                   i % 2 ? hgp::rollout_batch_request_t::REPLY_MOMENTS
                                                         : hgp::rollout_batch_request_t::REPLY_COST);
    if (i == 2) {  // one gain per candidate, time-varying offsets
      r.policy_steps = r.horizon;
      r.S.assign(size_t(r.horizon), r.S[0]);
      for (auto& offsets : r.k) offsets.assign(size_t(r.horizon), offsets[0]);
    }
    if (i == 3) r.x_weight[0][0] = -1;  // a refusal by the worker's value checks
    if (i == 4) r.version = 9;          // and one by the intake
    if (i == 5) r.propagation = hgp::rollout_batch_request_t::PROPAGATE_LINEARISED;
    std::vector<uint8_t> bytes(size_t(r.getEncodedSize()));
    r.encode(bytes.data(), 0, int(bytes.size()));
    requests.push_back(bytes);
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
  serve_all();  // warm-up
  long allocations = 0;
  {
    hgp_test::CountAllocations counter;
    serve_all();
    allocations = counter.count();
  }
  CHECK(counting.count == 12);
  CHECK(allocations == 0);
}

TEST_CASE("a linearised batch is served linearised, bit for bit the library's", "[daemon][batch][linearised]") {
  BatchServer server(hgpd_test::small_model());
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(6, 20, hgp::rollout_batch_request_t::REPLY_COST);
  r.cost_per_step = 1;
  r.mc_samples = 16;
  r.max_components = 2;
  r.propagation = hgp::rollout_batch_request_t::PROPAGATE_LINEARISED;
  r.exact = 1;
  const hgpd::BatchResponse reply = server.one(r);
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  CHECK(reply.variance_at_centre == HGP_PROPAGATE_LINEARISED);  // the rung that served it
  CHECK(reply.mc_samples == 16);
  CHECK(reply.max_components == 2);
  REQUIRE(reply.n_candidates == 6);
  REQUIRE(reply.n_cost_steps == 21);
  LibraryBatch lib(server.file.path, r);
  REQUIRE(lib.status == HGP_OK);
  check_costs_are_the_librarys(reply, lib, 6, 21);
  for (int c = 0; c < 6; ++c)
    CHECK(lib.stats[size_t(c)].centre_segment_steps == lib.stats[size_t(c)].segment_steps);
  // Exact: the same request and seed give the same bits again.
  const hgpd::BatchResponse again = server.one(r);
  REQUIRE(again.status == ResponseStatus::kOk);
  for (int c = 0; c < 6; ++c) CHECK(same_double(again.cost_mean[size_t(c)], reply.cost_mean[size_t(c)]));
  // The field is not ignored: the UT at the same rung gives other costs.
  hgp::rollout_batch_request_t ut = r;
  ut.propagation = hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED;
  const hgpd::BatchResponse unscented = server.one(ut);
  INFO(unscented.message);
  REQUIRE(unscented.status == ResponseStatus::kOk);
  CHECK(unscented.variance_at_centre == HGP_PROPAGATE_UNSCENTED);
  bool differs = false;
  for (int c = 0; c < 6; ++c) differs = differs || !same_double(unscented.cost_mean[size_t(c)], reply.cost_mean[size_t(c)]);
  CHECK(differs);
}

TEST_CASE("an exact linearised batch is refused where a plain one is degraded, and stays linearised",
          "[daemon][batch][exact][linearised]") {
  check_exact_refused_where_plain_degraded(hgp::rollout_batch_request_t::PROPAGATE_LINEARISED);
}

TEST_CASE("a propagation that does not exist is refused with the reason", "[daemon][batch]") {
  BatchServer server(hgpd_test::small_model());
  for (const int8_t bad : {int8_t(3), int8_t(-1), int8_t(127)}) {
    hgp::rollout_batch_request_t r = hgpd_test::batch_request(2, 10, hgp::rollout_batch_request_t::REPLY_COST);
    r.propagation = bad;
    const hgpd::BatchResponse reply = server.one(r);
    INFO(reply.message);
    CHECK(reply.status == ResponseStatus::kBadRequest);
    CHECK(reply.request_id == 77);
    CHECK(reply.n_candidates == 0);
    CHECK_THAT(reply.message, Catch::StartsWith("propagation " + std::to_string(int(bad)) + " is not"));
  }
}

TEST_CASE("a version-1 batch request is still served, with the unscented transform", "[daemon][batch][version1]") {
  // The old layout has a fingerprint of its own: the one clients built before version 2 send.
  REQUIRE(hgp::rollout_batch_request_v1_t::getHash() != hgp::rollout_batch_request_t::getHash());
  BatchServer server(hgpd_test::small_model());
  hgp::rollout_batch_request_t r = hgpd_test::batch_request(4, 20, hgp::rollout_batch_request_t::REPLY_COST);
  r.cost_per_step = 1;
  const hgpd::BatchResponse current = server.one(r);
  INFO(current.message);
  REQUIRE(current.status == ResponseStatus::kOk);
  hgp::rollout_batch_request_v1_t old = hgpd_test::as_version_1(r);
  const std::vector<uint8_t> old_wire = hgpd_test::wire_of(old);
  CHECK(hgpd::is_batch_request(old_wire.data(), old_wire.size()));
  auto replies = server.submit(old_wire);
  REQUIRE(replies.size() == 1);
  hgpd::BatchResponse served;
  std::string error;
  REQUIRE(hgpd::read_batch_response(replies[0].bytes.data(), replies[0].bytes.size(), &served, &error));
  INFO(served.message);
  REQUIRE(served.status == ResponseStatus::kOk);
  CHECK(served.variance_at_centre == HGP_PROPAGATE_UNSCENTED);
  REQUIRE(served.n_candidates == 4);
  for (int c = 0; c < 4; ++c) {
    CHECK(same_double(served.cost_mean[size_t(c)], current.cost_mean[size_t(c)]));
    for (int t = 0; t <= 20; ++t)
      CHECK(same_double(served.step_cost_mean[size_t(c) * 21 + size_t(t)], current.step_cost_mean[size_t(c) * 21 + size_t(t)]));
  }
  // A version field that disagrees with the layout is refused, with the reason.
  old.version = 2;
  replies = server.submit(hgpd_test::wire_of(old));
  REQUIRE(replies.size() == 1);
  hgpd::BatchResponse refused;
  REQUIRE(hgpd::read_batch_response(replies[0].bytes.data(), replies[0].bytes.size(), &refused, &error));
  CHECK(refused.status == ResponseStatus::kBadRequest);
  CHECK_THAT(refused.message, Catch::Contains("version 2 in the layout of version 1"));
}
