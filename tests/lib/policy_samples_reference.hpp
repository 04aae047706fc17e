// policy_samples_reference.hpp - the rollout's guard-sample loop as rollout.cpp wrote it
// before draw_policy_samples (process_segment, step 2), transcribed line for line: the
// reference draw_policy_samples must match bit for bit, in test_policy.cpp and hgp-bench.
#pragma once

#include "policy.hpp"

namespace hgp_test {

inline void reference_policy_samples(const hgp::PolicyStep& policy, const double* x_mean,
                                     const double* x_factor, const double* noise_factor,
                                     const double* normals, int n_samples, double* samples) {
  const int n = policy.n_x, nu = policy.n_u, d = n + nu;
  for (int k = 0; k < n_samples; ++k) {
    const double* z = normals + size_t(k / 2) * d;
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    double* xu = samples + size_t(k) * d;
    for (int r = 0; r < n; ++r) {  // x = mu + Lx z_x
      double v = 0;
      for (int c = 0; c <= r; ++c) v += x_factor[c * n + r] * z[c];
      xu[r] = x_mean[r] + sign * v;
    }
    double* e = xu + n;  // e = Ls z_e, then u = policy(x, e) in place
    for (int r = 0; r < nu; ++r) {
      double v = 0;
      for (int c = 0; c <= r; ++c) v += noise_factor[c * nu + r] * z[n + c];
      e[r] = sign * v;
    }
    hgp::policy_action(policy, xu, e, e);
  }
}

}  // namespace hgp_test
