// End to end over LCM: hgpd's Daemon in-process and RolloutClients, in a private network
// namespace only (tests tagged [.][lcm] are hidden; CMake runs them under unshare --net,
// ttl=0). Bit-for-bit equality with the library, concurrent clients, malformed messages
// on the wire, 1 MB replies counted end to end, the status message.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "daemon.hpp"
#include "daemon_test_support.hpp"
#include "hgp/daemon_status_t.hpp"
#include "rollout_client.hpp"
#include "wire.hpp"

using hgpd::ResponseStatus;

namespace {

// HGPD_TEST_LCM_URL overrides it for experiments (e.g. without recv_buf_size); it must
// keep ttl=0.
const char* const kUrl = [] {
  const char* url = std::getenv("HGPD_TEST_LCM_URL");
  return url && std::strstr(url, "ttl=0") ? url : "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
}();

// Refuses to run where multicast could leave the machine: a fresh network namespace has
// only the loopback interface.
void require_private_network_namespace() {
  if (!hgpd_test::only_loopback_interfaces())
    FAIL("LCM tests send multicast: run them inside `unshare --net` (see tests/daemon/CMakeLists.txt)");
}

struct RunningDaemon {
  RunningDaemon(const hgp::ModelSpec& spec, int max_horizon, int mc_samples, int workers = 2,
                int max_components = 4)
      : file("lcm_" + spec.name + ".hgp") {
    require_private_network_namespace();
    REQUIRE(hgpd_test::save(spec, file.path));
    options.model_path = file.path;
    options.lcm_url = kUrl;
    options.reply_lcm_url = kUrl;
    options.max_horizon = max_horizon;
    options.mc_samples = mc_samples;
    options.min_mc_samples = std::min(8, mc_samples);
    options.workers = workers;
    options.max_components = max_components;
    options.queue_capacity = 16;
    options.deadline_ms = 10000;
    options.quiet = true;
    daemon.reset(new hgpd::Daemon(options));
    std::string error;
    INFO(error);
    REQUIRE(daemon->start(&error));
  }
  hgpd_test::TempFile file;
  hgpd::DaemonOptions options;
  std::unique_ptr<hgpd::Daemon> daemon;
};

std::unique_ptr<hgpd::RolloutClient> open_client() {
  std::unique_ptr<hgpd::RolloutClient> client(new hgpd::RolloutClient());
  std::string error;
  INFO(error);
  REQUIRE(client->open(kUrl, kUrl, &error));
  return client;
}

}  // namespace

TEST_CASE("over LCM the daemon's answer equals the library rollout bit for bit", "[.][lcm]") {
  RunningDaemon d(hgpd_test::small_model(), 40, 64);
  auto client = open_client();
  for (int64_t seed : {5, 6}) {
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 40, seed);
    hgpd::RolloutResponse reply;
    std::string error;
    REQUIRE(client->call(&r, 5000, &reply, &error));
    INFO(reply.message);
    REQUIRE(reply.status == ResponseStatus::kOk);
    hgpd_test::LibraryRollout lib(d.file.path, hgp_limits{40, 4, 64}, r, 64, 4);
    REQUIRE(lib.status == HGP_OK);
    std::string why;
    CHECK(hgpd_test::same_bits(reply, lib, &why));
    INFO(why);
  }
}

TEST_CASE("two concurrent clients each get their own replies", "[.][lcm]") {
  RunningDaemon d(hgpd_test::small_model(), 20, 32);
  const int kRequests = 30;
  auto run_client = [&](int64_t seed_base, std::vector<hgpd::RolloutResponse>* out, std::string* failure) {
    auto client = open_client();
    for (int i = 0; i < kRequests; ++i) {
      hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 20, seed_base + i);
      hgpd::RolloutResponse reply;
      std::string error;
      if (!client->call(&r, 5000, &reply, &error)) {
        *failure = error;
        return;
      }
      if (reply.request_id != r.request_id) *failure = "foreign reply";
      out->push_back(std::move(reply));
    }
    if (!client->received().empty()) *failure = "replies nobody asked for";
  };
  std::vector<hgpd::RolloutResponse> a, b;
  std::string failure_a, failure_b;
  std::thread ta(run_client, 100, &a, &failure_a), tb(run_client, 200, &b, &failure_b);
  ta.join();
  tb.join();
  CHECK(failure_a.empty());
  CHECK(failure_b.empty());
  REQUIRE(a.size() == size_t(kRequests));
  REQUIRE(b.size() == size_t(kRequests));
  // Each client's replies are the rollouts of its own seeds.
  for (int i = 0; i < kRequests; i += 7) {
    hgpd_test::LibraryRollout lib_a(d.file.path, hgp_limits{20, 4, 32},
                                    hgpd_test::good_request(2, 1, 20, 100 + i), 32, 4);
    hgpd_test::LibraryRollout lib_b(d.file.path, hgp_limits{20, 4, 32},
                                    hgpd_test::good_request(2, 1, 20, 200 + i), 32, 4);
    std::string why;
    CHECK(hgpd_test::same_bits(a[size_t(i)], lib_a, &why));
    CHECK(hgpd_test::same_bits(b[size_t(i)], lib_b, &why));
  }
  std::set<int64_t> sequences;
  for (auto* replies : {&a, &b})
    for (const auto& r : *replies) sequences.insert(r.sequence);
  CHECK(sequences.size() == size_t(2 * kRequests));
  CHECK(*sequences.rbegin() == 2 * kRequests);
}

TEST_CASE("malformed messages on the wire get their status and the next request is served", "[.][lcm]") {
  RunningDaemon d(hgpd_test::small_model(), 20, 32);
  auto client = open_client();
  const hgp::rollout_request_t good = hgpd_test::good_request(2, 1, 10);
  std::string error;
  auto expect_good = [&] {
    hgp::rollout_request_t r = good;
    hgpd::RolloutResponse reply;
    REQUIRE(client->call(&r, 5000, &reply, &error));
    CHECK(reply.status == ResponseStatus::kOk);
  };
  // Sent raw: the reply channel and id are the client's, so replies reach it.
  auto send_and_wait = [&](std::vector<uint8_t> bytes, int64_t id) {
    hgpd::store_be64(bytes.data() + 16, uint64_t(id));
    REQUIRE(client->send_raw(bytes.data(), bytes.size(), &error));
    hgpd::RolloutResponse reply;
    REQUIRE(client->wait(id, 5000, &reply, &error));
    return reply;
  };
  hgp::rollout_request_t r = good;
  r.reply_channel = client->reply_channel();

  std::mt19937_64 rng(9);
  for (int i = 0; i < 20; ++i) {  // random bytes: counted, not answered
    std::vector<uint8_t> noise(size_t(rng() % 2000));
    for (uint8_t& b : noise) b = uint8_t(rng());
    REQUIRE(client->send_raw(noise.data(), noise.size(), &error));
  }
  expect_good();

  std::vector<uint8_t> bytes = hgpd_test::encode(r);
  bytes[7] ^= 0x10;
  CHECK(send_and_wait(bytes, 901).status == ResponseStatus::kBadRequest);
  expect_good();

  // policy_steps = -1: generated decode() would throw std::length_error (issue 9).
  bytes = hgpd_test::encode(r);
  const size_t policy_steps_at = 8 + 8 + 8 + 4 + r.reply_channel.size() + 1 + 12 + 8 * 6 + 4;
  hgpd::store_be32(bytes.data() + policy_steps_at, 0xffffffffu);
  CHECK(send_and_wait(bytes, 902).status == ResponseStatus::kBadRequest);
  expect_good();

  hgp::rollout_request_t bad = r;
  bad.x0_mean[1] = INFINITY;
  CHECK(send_and_wait(hgpd_test::encode(bad), 903).status == ResponseStatus::kBadRequest);
  bad = r;
  bad.x0_cov = {{1, 2}, {2, 1}};
  CHECK(send_and_wait(hgpd_test::encode(bad), 904).status == ResponseStatus::kBadRequest);
  bad = r;
  bad.horizon = 21;
  CHECK(send_and_wait(hgpd_test::encode(bad), 905).status == ResponseStatus::kBadRequest);
  bad = hgpd_test::good_request(3, 1, 10);
  bad.reply_channel = client->reply_channel();
  CHECK(send_and_wait(hgpd_test::encode(bad), 906).status == ResponseStatus::kModelMismatch);
  expect_good();
  CHECK(d.daemon->stats().dropped_unanswerable.load() >= 19);
  // The counters move just after the publish: give the worker a moment.
  for (int i = 0; i < 100 && d.daemon->stats().served.load() < 4; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(d.daemon->stats().served.load() == 4);
}

TEST_CASE("1 MB replies arrive every time, counted end to end by sequence number", "[.][lcm][big]") {
  // 14-D state, 7-D action, one mode: one component per step, 968 B per step.
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 14;
  sizes.n_u = 7;
  sizes.n_modes = 1;
  sizes.n_transitions = 0;
  sizes.n_inducing = 4;
  sizes.n_sv = 0;
  hgp::ModelSpec spec = hgp_test::synthetic_model(sizes, 3);
  spec.name = "one-megabyte";
  const int horizon = 1083;
  RunningDaemon d(spec, horizon, 4, 2, 1);
  auto client = open_client();
  const size_t reply_bytes = hgpd::max_response_bytes(14, horizon, 1) - 255 - 63;  // empty strings
  INFO("reply of about " << reply_bytes << " B");
  REQUIRE(reply_bytes >= 1000000);
  hgp::rollout_request_t r = hgpd_test::good_request(14, 7, horizon);

  // Sequential, then bursts of 4 outstanding requests (two workers reply back to back).
  const int kSequential = 30, kBursts = 5, kBurst = 4;
  int arrived = 0, sent = 0;
  std::vector<int64_t> sequences;
  std::string error;
  for (int i = 0; i < kSequential; ++i) {
    hgpd::RolloutResponse reply;
    ++sent;
    if (client->call(&r, 10000, &reply, &error)) {
      ++arrived;
      sequences.push_back(reply.sequence);
      CHECK(reply.status == ResponseStatus::kOk);
      CHECK(reply.n_steps() == horizon + 1);
    }
  }
  for (int b = 0; b < kBursts; ++b) {
    std::vector<int64_t> ids(kBurst);
    for (int64_t& id : ids) {
      ++sent;
      REQUIRE(client->send(&r, &id, &error));
    }
    for (int64_t id : ids) {
      hgpd::RolloutResponse reply;
      if (client->wait(id, 10000, &reply, &error)) {
        ++arrived;
        sequences.push_back(reply.sequence);
      }
    }
  }
  std::sort(sequences.begin(), sequences.end());
  bool consecutive = true;
  for (size_t i = 0; i < sequences.size(); ++i) consecutive = consecutive && sequences[i] == int64_t(i) + 1;
  std::printf("1 MB replies (%zu B each): %d of %d arrived; client SO_RCVBUF granted %lld B, "
              "daemon %lld B\n",
              reply_bytes, arrived, sent, static_cast<long long>(client->recv_buffer_granted()),
              static_cast<long long>(d.daemon->recv_buffer_granted()));
  CHECK(arrived == sent);
  CHECK(consecutive);
  CHECK(client->malformed_replies() == 0);
  CHECK(d.daemon->stats().publish_failures.load() == 0);
}

TEST_CASE("the daemon publishes its status on HGP_STATUS", "[.][lcm]") {
  RunningDaemon d(hgpd_test::small_model(), 20, 32);
  auto client = open_client();
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  hgpd::RolloutResponse reply;
  std::string error;
  REQUIRE(client->call(&r, 5000, &reply, &error));
  const uint8_t junk[3] = {1, 2, 3};
  REQUIRE(client->send_raw(junk, 3, &error));

  lcm_t* listener = lcm_create(kUrl);
  REQUIRE(listener);
  hgp::daemon_status_t status;
  bool got = false;
  struct Ctx {
    hgp::daemon_status_t* status;
    bool* got;
  } ctx{&status, &got};
  lcm_subscription_t* sub = lcm_subscribe(
      listener, hgpd::kStatusChannel,
      [](const lcm_recv_buf_t* rbuf, const char*, void* user) {
        Ctx* c = static_cast<Ctx*>(user);
        // Our own daemon's message: trusted, the generated decode is fine here.
        *c->got = c->status->decode(rbuf->data, 0, int(rbuf->data_size)) > 0;
      },
      &ctx);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let the junk be counted
  d.daemon->publish_status();
  for (int i = 0; i < 20 && !got; ++i) lcm_handle_timeout(listener, 100);
  lcm_unsubscribe(listener, sub);
  lcm_destroy(listener);
  REQUIRE(got);
  CHECK(status.served == 1);
  CHECK(status.received == 2);
  CHECK(status.dropped_unanswerable == 1);
  CHECK(status.model_name == "daemon-test-1");
  CHECK(status.workers == 2);
  CHECK(status.recv_buf_granted > 0);
  CHECK(status.latency_p50_us > 0);
  // Its announcement as a group member: alone, serving, on the default channel.
  CHECK(status.daemon_id == d.daemon->daemon_id());
  CHECK(status.request_channel == "HGP_ROLLOUT_REQUEST");
  CHECK(status.membership == hgp::daemon_status_t::MEMBERSHIP_SERVING);
  CHECK(status.group_size == 1);
  CHECK(status.not_owner == 0);
  CHECK(status.n_x == 2);
  CHECK(status.max_horizon == 20);
  CHECK(reply.daemon_id == d.daemon->daemon_id());
  bool counted_short = false;
  for (int i = 0; i < status.n_reject_reasons; ++i)
    if (status.reject_reasons[size_t(i)] == "too_short") counted_short = status.reject_counts[size_t(i)] == 1;
  CHECK(counted_short);
}
