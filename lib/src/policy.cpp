// policy.cpp - linear Gaussian policy: actions and the joint p(x, u).
#include "policy.hpp"

#include <cmath>

#include "gaussian_merge.hpp"

namespace hgp {

PolicyStep policy_step(const hgp_policy& policy, int n_x, int n_u, int t) {
  const int index = policy.n_steps == 1 ? 0 : t;
  PolicyStep step;
  step.n_x = n_x;
  step.n_u = n_u;
  step.gain = policy.K + size_t(index) * n_u * n_x;
  step.offset = policy.k + size_t(index) * n_u;
  step.noise = policy.S + size_t(index) * n_u * n_u;
  step.u_min = policy.u_min;
  step.u_max = policy.u_max;
  return step;
}

void policy_action(const PolicyStep& step, const double* x, const double* e, double* u) {
  for (int r = 0; r < step.n_u; ++r) {
    const double* gain_row = step.gain + size_t(r) * step.n_x;
    double value = step.offset[r];
    for (int c = 0; c < step.n_x; ++c) value += gain_row[c] * x[c];
    value += e[r];
    if (step.u_min && value < step.u_min[r]) value = step.u_min[r];
    if (step.u_max && value > step.u_max[r]) value = step.u_max[r];
    u[r] = value;
  }
}

void policy_joint_exact(const PolicyStep& step, const double* x_mean, const double* x_cov,
                        double* joint_mean, double* joint_cov) {
  const int n_x = step.n_x, n_u = step.n_u, d = n_x + n_u;
  for (int i = 0; i < n_x; ++i) joint_mean[i] = x_mean[i];
  for (int r = 0; r < n_u; ++r) {
    const double* gain_row = step.gain + size_t(r) * n_x;
    double value = step.offset[r];
    for (int c = 0; c < n_x; ++c) value += gain_row[c] * x_mean[c];
    joint_mean[n_x + r] = value;
  }
  // x block
  for (int j = 0; j < n_x; ++j)
    for (int i = 0; i < n_x; ++i) joint_cov[j * d + i] = x_cov[j * n_x + i];
  // K P: rows u, columns x  (stored below the x block, column j = x_j)
  for (int j = 0; j < n_x; ++j) {
    const double* p_col = x_cov + size_t(j) * n_x;  // column j of P (symmetric)
    for (int r = 0; r < n_u; ++r) {
      const double* gain_row = step.gain + size_t(r) * n_x;
      double value = 0;
      for (int c = 0; c < n_x; ++c) value += gain_row[c] * p_col[c];
      joint_cov[j * d + n_x + r] = value;
      joint_cov[(n_x + r) * d + j] = value;
    }
  }
  // K P K^T + S (lower triangle computed, then mirrored)
  for (int s = 0; s < n_u; ++s) {
    const double* gain_s = step.gain + size_t(s) * n_x;
    for (int r = s; r < n_u; ++r) {
      double value = 0;
      for (int j = 0; j < n_x; ++j) value += joint_cov[j * d + n_x + r] * gain_s[j];
      value += step.noise[s * n_u + r];
      joint_cov[(n_x + s) * d + n_x + r] = value;
      joint_cov[(n_x + r) * d + n_x + s] = value;
    }
  }
}

bool policy_clip_inactive(const PolicyStep& step, const double* joint_mean, const double* joint_cov,
                          double n_sigma) {
  if (!step.clipped()) return true;
  const int n_x = step.n_x, d = n_x + step.n_u;
  for (int r = 0; r < step.n_u; ++r) {
    const int i = n_x + r;
    const double var = joint_cov[size_t(i) * d + i];
    if (!(var >= 0)) return false;
    const double margin = n_sigma * std::sqrt(var), mean = joint_mean[i];
    if (step.u_min && !(step.u_min[r] < mean - margin)) return false;
    if (step.u_max && !(mean + margin < step.u_max[r])) return false;
  }
  return true;
}

void policy_joint_unscented(const PolicyStep& step, const UtWeights& weights,
                            const double* x_mean, const double* x_factor,
                            const double* noise_factor, double* points, double* outputs,
                            double* joint_factor, double* joint_mean, double* joint_cov) {
  const int n_x = step.n_x, n_u = step.n_u, d = n_x + n_u;
  // z = (x, e): mean [mu; 0], factor blockdiag(Lx, Ls).
  for (int i = 0; i < d * d; ++i) joint_factor[i] = 0;
  for (int j = 0; j < n_x; ++j)
    for (int i = 0; i < n_x; ++i) joint_factor[j * d + i] = x_factor[j * n_x + i];
  for (int j = 0; j < n_u; ++j)
    for (int i = 0; i < n_u; ++i) joint_factor[(n_x + j) * d + n_x + i] = noise_factor[j * n_u + i];
  for (int i = 0; i < n_x; ++i) joint_mean[i] = x_mean[i];
  for (int i = n_x; i < d; ++i) joint_mean[i] = 0;
  ut_sigma_points(weights, joint_mean, joint_factor, points);
  const int n_points = ut_point_count(d);
  for (int p = 0; p < n_points; ++p) {
    const double* z = points + size_t(p) * d;
    double* out = outputs + size_t(p) * d;
    for (int i = 0; i < n_x; ++i) out[i] = z[i];
    policy_action(step, z, z + n_x, out + n_x);
  }
  ut_moments(weights, d, outputs, joint_mean, joint_cov);
}

}  // namespace hgp
