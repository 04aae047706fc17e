// batch_test_support.hpp - batch requests for the daemon tests and the fuzz seeds: a
// well-formed one for the 2-D fixture model (daemon_test_support.hpp, small_model), the same
// request in version 1's layout, and the wire bytes of either.
#pragma once

#include <cstdint>
#include <vector>

#include "hgp/rollout_batch_request_t.hpp"
#include "hgp/rollout_batch_request_v1_t.hpp"

namespace hgpd_test {

// n candidates on the 2-D fixture model: gain -0.1 - 0.01 c, offset 0.01 c.
inline hgp::rollout_batch_request_t batch_request(int n, int horizon, int8_t mode) {
  hgp::rollout_batch_request_t r;
  r.utime = 0;
  r.request_id = 77;
  r.reply_channel = "TEST_REPLY";
  r.version = 2;
  r.n_x = 2;
  r.n_u = 1;
  r.horizon = horizon;
  r.x0_mean = {0.05, 0.05};
  r.x0_cov = {{1e-3, 0}, {0, 1e-3}};
  r.initial_mode = 0;
  r.n_candidates = n;
  r.policy_steps = 1;
  r.gain_steps = 1;
  r.K.assign(size_t(n), std::vector<std::vector<std::vector<double>>>(1, std::vector<std::vector<double>>(1, std::vector<double>(2))));
  r.k.assign(size_t(n), std::vector<std::vector<double>>(1, std::vector<double>(1)));
  for (int c = 0; c < n; ++c) {
    r.K[size_t(c)][0][0] = {-0.1 - 0.01 * c, -0.1};
    r.k[size_t(c)][0][0] = 0.01 * c;
  }
  r.S = {{{1e-4}}};
  r.n_u_bounds = 0;
  r.mc_samples = 0;
  r.max_components = 0;
  r.deadline_us = 0;
  r.seed = 9;
  r.ut_alpha = r.ut_beta = r.ut_kappa = 0;
  r.propagation = hgp::rollout_batch_request_t::PROPAGATE_UNSCENTED;
  r.exact = 0;
  r.reply_mode = mode;
  r.cost_kind = hgp::rollout_batch_request_t::COST_QUADRATIC;
  r.cost_per_step = 0;
  r.n_targets = 1;
  r.x_target = {{0.3, 0.0}};
  r.x_weight = {{1.0, 0.0}, {0.0, 0.5}};
  r.n_u_target = 0;
  r.n_u_weight = 1;
  r.u_weight = {{0.1}};
  return r;
}

// The request as a client built before version 2 sends it.
inline hgp::rollout_batch_request_v1_t as_version_1(const hgp::rollout_batch_request_t& r) {
  hgp::rollout_batch_request_v1_t v;
  v.utime = r.utime;
  v.request_id = r.request_id;
  v.reply_channel = r.reply_channel;
  v.version = 1;
  v.n_x = r.n_x;
  v.n_u = r.n_u;
  v.horizon = r.horizon;
  v.x0_mean = r.x0_mean;
  v.x0_cov = r.x0_cov;
  v.initial_mode = r.initial_mode;
  v.n_candidates = r.n_candidates;
  v.policy_steps = r.policy_steps;
  v.gain_steps = r.gain_steps;
  v.K = r.K;
  v.k = r.k;
  v.S = r.S;
  v.n_u_bounds = r.n_u_bounds;
  v.u_min = r.u_min;
  v.u_max = r.u_max;
  v.mc_samples = r.mc_samples;
  v.max_components = r.max_components;
  v.deadline_us = r.deadline_us;
  v.seed = r.seed;
  v.ut_alpha = r.ut_alpha;
  v.ut_beta = r.ut_beta;
  v.ut_kappa = r.ut_kappa;
  v.exact = r.exact;
  v.reply_mode = r.reply_mode;
  v.cost_kind = r.cost_kind;
  v.cost_per_step = r.cost_per_step;
  v.n_targets = r.n_targets;
  v.x_target = r.x_target;
  v.x_weight = r.x_weight;
  v.n_u_target = r.n_u_target;
  v.u_target = r.u_target;
  v.n_u_weight = r.n_u_weight;
  v.u_weight = r.u_weight;
  return v;
}

template <typename Message>
inline std::vector<uint8_t> wire_of(const Message& m) {
  std::vector<uint8_t> bytes(size_t(m.getEncodedSize()));
  m.encode(bytes.data(), 0, int(bytes.size()));
  return bytes;
}

}  // namespace hgpd_test
