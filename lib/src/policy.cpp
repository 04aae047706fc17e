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

void policy_joint_factor(const PolicyStep& step, const double* x_factor, const double* noise_factor,
                         double* joint_factor) {
  const int n_x = step.n_x, n_u = step.n_u, d = n_x + n_u;
  for (int c = 0; c < n_x; ++c) {
    double* column = joint_factor + size_t(c) * d;
    const double* l = x_factor + size_t(c) * n_x;  // L_P(.., c): zero above c
    for (int i = 0; i < c; ++i) column[i] = 0;
    for (int i = c; i < n_x; ++i) column[i] = l[i];
    for (int r = 0; r < n_u; ++r) {  // (K L_P)(r, c)
      const double* gain_row = step.gain + size_t(r) * n_x;
      double value = 0;
      for (int k = c; k < n_x; ++k) value += gain_row[k] * l[k];
      column[n_x + r] = value;
    }
  }
  for (int c = 0; c < n_u; ++c) {
    double* column = joint_factor + size_t(n_x + c) * d;
    for (int i = 0; i < n_x; ++i) column[i] = 0;
    for (int r = 0; r < n_u; ++r) column[n_x + r] = noise_factor[size_t(c) * n_u + r];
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

namespace {

// v = L z for lower-triangular L (n x n, column-major), column by column: each v_r
// receives L[c][r] z[c] in the order c = 0..r, as the row-by-row loop adds them.
void lower_product(int n, const double* factor, const double* z, double* v) {
  for (int r = 0; r < n; ++r) v[r] = 0;
  for (int c = 0; c < n; ++c) {
    const double* column = factor + size_t(c) * n;
    const double zc = z[c];
    for (int r = c; r < n; ++r) v[r] += column[r] * zc;
  }
}

// kPairs antithetic pairs at once (kMostPairs, or half as many for a short batch),
// vectorised across the pairs' samples: the block's normals and x are transposed into
// stack scratch so that each multiply-add of the triangular and gain products is one
// lane of a two-lane vector (GCC's generic vectors:
// SSE2 on x86-64, and lane by lane IEEE, so the same bits as the scalar loop). Written
// as plain loops GCC vectorises the wrong loop (in-order reductions over c).
// Slots 0..kPairs-1 are the plus samples 0, 2, ..., slots kPairs.. the minus samples 1, 3, ...
typedef double Lanes __attribute__((vector_size(16)));
constexpr int kMostPairs = 8;
constexpr int kScratchLanes = 1024;  // 16 KB of stack; the arm needs 3 KB

bool block_fits(int n_x, int n_u) {  // for the largest block, so for every block
  return size_t(n_x + n_u) * (kMostPairs / 2) + size_t(n_x) * kMostPairs <= size_t(kScratchLanes);
}

inline Lanes broadcast(double value) { return Lanes{value, value}; }

template <int P>
void draw_block(const PolicyStep& step, const double* x_mean, const double* x_factor,
                const double* noise_factor, const double* normals, double* samples) {
  static_assert(P % 2 == 0 && P <= kMostPairs, "whole lanes within the scratch");
  constexpr int kPairs = P, kBlock = 2 * kPairs, kPairLanes = kPairs / 2, kBlockLanes = kBlock / 2;
  const int n_x = step.n_x, n_u = step.n_u, d = n_x + n_u;
  Lanes scratch[kScratchLanes];
  Lanes* zt = scratch;                          // (d x kPairLanes): pair j's z[c] in zt[c][j / 2][j % 2]
  Lanes* xt = scratch + size_t(d) * kPairLanes;  // (n_x x kBlockLanes): slot s's x[r] in xt[r][s / 2][s % 2]
  for (int j = 0; j < kPairs; ++j)
    for (int c = 0; c < d; ++c) zt[size_t(c) * kPairLanes + j / 2][j % 2] = normals[size_t(j) * d + c];
  // x = mu +- Lx z_x
  for (int r = 0; r < n_x; ++r) {
    Lanes v[kPairLanes] = {};
    for (int c = 0; c <= r; ++c) {
      const Lanes l = broadcast(x_factor[size_t(c) * n_x + r]);
      const Lanes* z = zt + size_t(c) * kPairLanes;
      for (int q = 0; q < kPairLanes; ++q) v[q] += l * z[q];
    }
    const Lanes mu = broadcast(x_mean[r]);
    Lanes* x = xt + size_t(r) * kBlockLanes;
    for (int q = 0; q < kPairLanes; ++q) {
      x[q] = mu + v[q];
      x[kPairLanes + q] = mu - v[q];
    }
  }
  const auto sample = [&](int slot) {
    return samples + size_t(slot < kPairs ? 2 * slot : 2 * (slot - kPairs) + 1) * d;
  };
  // u = clip(k + K x + e), e = +- Ls z_e, row by row
  for (int r = 0; r < n_u; ++r) {
    Lanes e[kPairLanes] = {};
    for (int c = 0; c <= r; ++c) {
      const Lanes l = broadcast(noise_factor[size_t(c) * n_u + r]);
      const Lanes* z = zt + size_t(n_x + c) * kPairLanes;
      for (int q = 0; q < kPairLanes; ++q) e[q] += l * z[q];
    }
    Lanes u[kBlockLanes];
    for (Lanes& lane : u) lane = broadcast(step.offset[r]);
    const double* gain = step.gain + size_t(r) * n_x;
    for (int c = 0; c < n_x; ++c) {
      const Lanes g = broadcast(gain[c]);
      const Lanes* x = xt + size_t(c) * kBlockLanes;
      for (int q = 0; q < kBlockLanes; ++q) u[q] += g * x[q];
    }
    for (int q = 0; q < kPairLanes; ++q) {
      u[q] += e[q];
      u[kPairLanes + q] += -e[q];
    }
    if (step.u_min) {
      const Lanes lo = broadcast(step.u_min[r]);
      for (Lanes& lane : u) lane = lane < lo ? lo : lane;
    }
    if (step.u_max) {
      const Lanes hi = broadcast(step.u_max[r]);
      for (Lanes& lane : u) lane = lane > hi ? hi : lane;
    }
    for (int slot = 0; slot < kBlock; ++slot) sample(slot)[n_x + r] = u[slot / 2][slot % 2];
  }
  for (int slot = 0; slot < kBlock; ++slot) {
    double* out = sample(slot);
    for (int r = 0; r < n_x; ++r) out[r] = xt[size_t(r) * kBlockLanes + slot / 2][slot % 2];
  }
}

}  // namespace

void draw_policy_samples(const PolicyStep& step, const double* x_mean, const double* x_factor,
                         const double* noise_factor, const double* normals, int n_samples,
                         double* samples) {
  const int n_x = step.n_x, n_u = step.n_u, d = n_x + n_u;
  int k = 0;
  if (block_fits(n_x, n_u)) {
    for (; k + 2 * kMostPairs <= n_samples; k += 2 * kMostPairs)
      draw_block<kMostPairs>(step, x_mean, x_factor, noise_factor, normals + size_t(k / 2) * d,
                             samples + size_t(k) * d);
    if (k + kMostPairs <= n_samples) {
      draw_block<kMostPairs / 2>(step, x_mean, x_factor, noise_factor, normals + size_t(k / 2) * d,
                                 samples + size_t(k) * d);
      k += kMostPairs;
    }
  }
  for (; k < n_samples; k += 2) {
    const double* z = normals + size_t(k / 2) * d;
    double* plus = samples + size_t(k) * d;
    // v = Lx z_x and Ls z_e into the plus sample, then both samples from them.
    lower_product(n_x, x_factor, z, plus);
    lower_product(n_u, noise_factor, z + n_x, plus + n_x);
    if (k + 1 < n_samples) {
      double* minus = plus + d;
      for (int r = 0; r < n_x; ++r) minus[r] = x_mean[r] - plus[r];
      for (int r = n_x; r < d; ++r) minus[r] = -plus[r];
      policy_action(step, minus, minus + n_x, minus + n_x);
    }
    for (int r = 0; r < n_x; ++r) plus[r] = x_mean[r] + plus[r];
    policy_action(step, plus, plus + n_x, plus + n_x);
  }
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
