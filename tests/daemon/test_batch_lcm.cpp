// Batch requests end to end over LCM (hgpd's Daemon in-process, a BatchClient), in a
// private network namespace only like test_daemon_lcm.cpp: a 64-candidate batch of
// time-varying policies (a request of ~90 KB, reassembled from fragments) gets a cost
// reply under 8 KB whose costs equal the in-process library's bit for bit, and a
// single request of today's type is served beside it.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>

#include "batch_client.hpp"
#include "daemon.hpp"
#include "daemon_test_support.hpp"
#include "rollout_client.hpp"

using hgpd::ResponseStatus;

namespace {

const char* const kBatchUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

}  // namespace

TEST_CASE("over LCM a 64-candidate cost batch is answered in one small reply", "[.][lcm]") {
  if (!hgpd_test::only_loopback_interfaces())
    FAIL("LCM tests send multicast: run them inside `unshare --net` (see tests/daemon/CMakeLists.txt)");
  hgpd_test::TempFile file("lcm_batch.hgp");
  REQUIRE(hgpd_test::save(hgpd_test::small_model(), file.path));
  hgpd::DaemonOptions options;
  options.model_path = file.path;
  options.lcm_url = kBatchUrl;
  options.reply_lcm_url = kBatchUrl;
  options.max_horizon = 60;
  options.mc_samples = 32;
  options.min_mc_samples = 8;
  options.workers = 2;
  options.max_components = 4;
  options.queue_capacity = 8;
  options.deadline_ms = 20000;
  options.quiet = true;
  hgpd::Daemon daemon(options);
  std::string error;
  INFO(error);
  REQUIRE(daemon.start(&error));

  hgp::rollout_batch_request_t r;
  r.version = 2;
  r.n_x = 2;
  r.n_u = 1;
  r.horizon = 60;
  r.x0_mean = {0.05, 0.05};
  r.x0_cov = {{1e-3, 0}, {0, 1e-3}};
  r.initial_mode = -2;
  r.n_candidates = 64;
  r.policy_steps = 60;
  r.gain_steps = 60;
  r.K.resize(64);
  r.k.resize(64);
  for (int c = 0; c < 64; ++c) {
    r.K[size_t(c)].assign(60, {{-0.1 - 0.002 * c, -0.1}});
    r.k[size_t(c)].assign(60, {0.001 * c});
  }
  r.S.assign(60, {{1e-4}});
  r.n_u_bounds = 0;
  r.mc_samples = 0;
  r.max_components = 0;
  r.deadline_us = 0;
  r.seed = 3;
  r.ut_alpha = r.ut_beta = r.ut_kappa = 0;
  r.propagation = hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED;
  r.exact = 1;
  r.reply_mode = hgp::rollout_batch_request_t::REPLY_COST;
  r.cost_kind = hgp::rollout_batch_request_t::COST_SATURATING;
  r.cost_per_step = 0;
  r.n_targets = 1;
  r.x_target = {{0.3, 0.0}};
  r.x_weight = {{4.0, 0.0}, {0.0, 1.0}};
  r.n_u_target = 0;
  r.n_u_weight = 0;

  hgpd::BatchClient client;
  REQUIRE(client.open(kBatchUrl, &error));
  int64_t id = 0;
  size_t request_bytes = 0, reply_bytes = 0;
  REQUIRE(client.send(&r, &id, &request_bytes, &error));
  CHECK(request_bytes > 64000);  // several UDP fragments
  hgpd::BatchResponse reply;
  REQUIRE(client.wait(id, 20000, &reply, &reply_bytes, &error));
  INFO(reply.message);
  REQUIRE(reply.status == ResponseStatus::kOk);
  REQUIRE(reply.n_candidates == 64);
  CHECK(reply_bytes <= 8192);
  CHECK(reply.mc_samples == 32);

  // The same batch in-process through the library.
  char message[256];
  hgp_model* model = nullptr;
  REQUIRE(hgp_model_load_file(file.path.c_str(), &model, message, sizeof(message)) == HGP_OK);
  const hgp_limits limits{60, 4, 32};
  hgp_workspace* workspace = nullptr;
  REQUIRE(hgp_workspace_new(model, &limits, &workspace) == HGP_OK);
  const double x0_mean[2] = {0.05, 0.05}, x0_cov[4] = {1e-3, 0, 0, 1e-3};
  std::vector<std::vector<double>> K(64), k(64);
  std::vector<double> S(60, 1e-4);
  std::vector<hgp_policy> policies(64);
  for (int c = 0; c < 64; ++c) {
    for (int t = 0; t < 60; ++t) {
      K[size_t(c)].push_back(-0.1 - 0.002 * c);
      K[size_t(c)].push_back(-0.1);
      k[size_t(c)].push_back(0.001 * c);
    }
    policies[size_t(c)] = hgp_policy{60, K[size_t(c)].data(), k[size_t(c)].data(), S.data(), nullptr, nullptr};
  }
  const double target[2] = {0.3, 0.0}, weight[4] = {4.0, 0.0, 0.0, 1.0};
  const hgp_cost cost{HGP_COST_SATURATING, 1, target, weight, nullptr, nullptr};
  hgp_batch_request batch{};
  hgp_rollout_request_init(&batch.base);
  batch.base.horizon = 60;
  batch.base.x0_mean = x0_mean;
  batch.base.x0_cov = x0_cov;
  batch.base.initial_mode = -2;
  batch.base.seed = 3;
  batch.exact = 1;
  batch.n_candidates = 64;
  batch.policies = policies.data();
  batch.cost = &cost;
  const size_t cb = hgp_cost_summary_size(60);
  std::vector<double> memory(64 * cb / 8);
  std::vector<hgp_cost_summary> costs(64);
  for (int c = 0; c < 64; ++c)
    REQUIRE(hgp_cost_summary_bind(&costs[size_t(c)], 60, memory.data() + size_t(c) * cb / 8, cb) == HGP_OK);
  REQUIRE(hgp_rollout_batch(model, workspace, &batch, nullptr, nullptr, costs.data(), nullptr) == HGP_OK);
  for (int c = 0; c < 64; ++c) {
    INFO("candidate " << c);
    CHECK(std::memcmp(&reply.cost_mean[size_t(c)], &costs[size_t(c)].total_mean, sizeof(double)) == 0);
  }
  hgp_workspace_free(workspace);
  hgp_model_free(model);

  // Today's request type on the same daemon.
  hgpd::RolloutClient single;
  REQUIRE(single.open(kBatchUrl, kBatchUrl, &error));
  hgp::rollout_request_t old = hgpd_test::good_request(2, 1, 20);
  hgpd::RolloutResponse old_reply;
  REQUIRE(single.call(&old, 10000, &old_reply, &error));
  CHECK(old_reply.status == ResponseStatus::kOk);
  daemon.shutdown();
}
