#include "request_builder.hpp"

#include <algorithm>

namespace hgpd {

hgp::rollout_request_t build_request(const hgp::Scenario& s, const RequestOptions& o) {
  hgp::rollout_request_t r;
  r.utime = 0;
  r.request_id = 0;
  r.n_x = s.n_x;
  r.n_u = s.n_u;
  r.horizon = o.horizon > 0 ? o.horizon : s.horizon;
  r.x0_mean = s.x0_mean;
  r.x0_cov.assign(size_t(s.n_x), std::vector<double>(size_t(s.n_x)));
  for (int i = 0; i < s.n_x; ++i)
    for (int j = 0; j < s.n_x; ++j) r.x0_cov[size_t(i)][size_t(j)] = s.x0_cov[size_t(i * s.n_x + j)];
  r.initial_mode = o.initial_mode;
  // Entries past the horizon are never used (a scenario may list one per recorded row):
  // send only what the rollout needs, so the request stays within the daemon's limits.
  r.policy_steps = s.policy_steps == 1 ? 1 : std::min(s.policy_steps, r.horizon);
  const size_t n_x = size_t(s.n_x), n_u = size_t(s.n_u);
  r.K.assign(size_t(r.policy_steps), std::vector<std::vector<double>>(n_u, std::vector<double>(n_x)));
  r.k.assign(size_t(r.policy_steps), std::vector<double>(n_u));
  r.S.assign(size_t(r.policy_steps), std::vector<std::vector<double>>(n_u, std::vector<double>(n_u)));
  for (size_t t = 0; t < size_t(r.policy_steps); ++t)
    for (size_t a = 0; a < n_u; ++a) {
      for (size_t b = 0; b < n_x; ++b) r.K[t][a][b] = s.K[(t * n_u + a) * n_x + b];
      r.k[t][a] = s.k[t * n_u + a];
      for (size_t b = 0; b < n_u; ++b) r.S[t][a][b] = s.S[(t * n_u + a) * n_u + b];
    }
  const bool bounded = !s.u_min.empty() || !s.u_max.empty();
  r.n_u_bounds = bounded ? s.n_u : 0;
  if (bounded) {
    // One side missing = unbounded on that side.
    r.u_min = s.u_min.empty() ? std::vector<double>(n_u, -1e100) : s.u_min;
    r.u_max = s.u_max.empty() ? std::vector<double>(n_u, 1e100) : s.u_max;
  }
  r.mc_samples = o.mc_samples;
  r.max_components = o.max_components;
  r.deadline_us = o.deadline_us;
  r.seed = o.seed;
  r.ut_alpha = 0;
  r.ut_beta = 0;
  r.ut_kappa = 0;
  return r;
}

}  // namespace hgpd
