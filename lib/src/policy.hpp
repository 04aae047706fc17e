// policy.hpp - the time-varying linear Gaussian policy of a request (hgp.h):
//   u_t = clip(K_t x_t + k_t + e_t, u_min, u_max),  e_t ~ N(0, S_t)
// and the joint Gaussian p(x, u) the rollout needs at each step.
// K_t is row-major (n_u x n_x) as in the C API; everything else column-major.
#pragma once

#include "hgp/hgp.h"
#include "unscented.hpp"

namespace hgp {

// The policy entry of step t (time-invariant when n_steps == 1).
struct PolicyStep {
  int n_x = 0, n_u = 0;
  const double* gain = nullptr;    // K_t (n_u x n_x) row-major
  const double* offset = nullptr;  // k_t (n_u)
  const double* noise = nullptr;   // S_t (n_u x n_u), symmetric
  const double* u_min = nullptr;   // (n_u) or nullptr
  const double* u_max = nullptr;   // (n_u) or nullptr
  bool clipped() const { return u_min || u_max; }
};

PolicyStep policy_step(const hgp_policy& policy, int n_x, int n_u, int t);

// u = clip(K x + k + e) for one x (n_x) and noise e (n_u); u may alias e.
void policy_action(const PolicyStep& step, const double* x, const double* e, double* u);

// Exact joint of x ~ N(x_mean, x_cov) and the unclipped u: mean [mu; K mu + k],
// cov [[P, P K^T]; [K P, K P K^T + S]] (n_xu x n_xu, n_xu = n_x + n_u).
void policy_joint_exact(const PolicyStep& step, const double* x_mean, const double* x_cov,
                        double* joint_mean, double* joint_cov);

// A lower Cholesky factor of policy_joint_exact's covariance from those of P (x_factor,
// n_x x n_x) and S (noise_factor, n_u x n_u), all column-major: [[L_P, 0]; [K L_P, L_S]],
// so no factorisation of the n_xu x n_xu matrix is needed.
void policy_joint_factor(const PolicyStep& step, const double* x_factor, const double* noise_factor,
                         double* joint_factor);

// True when the clip cannot act, to n_sigma standard deviations: for every action r with
// a bound, the unclipped joint's u marginal (joint_mean, joint_cov from policy_joint_exact,
// n_xu x n_xu) has u_min[r] < mean - n_sigma sd and mean + n_sigma sd < u_max[r]. Then the
// clipped and unclipped joints differ by far less than any sampling error (n_sigma = 8:
// a bound is crossed with probability below 6.3e-16 per side) and the exact joint may
// replace the UT through the clip. True without bounds; false for a NaN or negative
// variance, and for a zero-variance coordinate at a bound.
bool policy_clip_inactive(const PolicyStep& step, const double* joint_mean, const double* joint_cov,
                          double n_sigma);

// The rollout's guard samples of (x, u) from standard normals: pair p uses
// z = normals[p d .. p d + d) (d = n_xu), split as (z_x, z_e); its samples 2p and 2p + 1 are
//   x = x_mean +- x_factor z_x,  e = +- noise_factor z_e,  u = policy_action(x, e)
// (antithetic), stored as samples[k d .. k d + d) = (x, u); an odd n_samples leaves out the
// last minus sample. normals holds (n_samples + 1) / 2 pairs. Factors are lower
// triangular, column-major. Every sum is taken in the order of the plain loop
//   v_r = 0; v_r += L[c][r] z[c] for c = 0..r;  u_r = k_r; u_r += K[r][c] x[c] for c = 0..n_x-1; u_r += e_r
// so the result is bitwise that loop's (NaN payloads aside). The products with the factors
// are done once per pair (the minus sample is mu - v), and blocks of 16 samples are
// computed together, vectorised across samples, in at most 16 KB of stack (states too
// large for that go pair by pair).
void draw_policy_samples(const PolicyStep& step, const double* x_mean, const double* x_factor,
                         const double* noise_factor, const double* normals, int n_samples,
                         double* samples);

// Joint through the clip by the unscented transform over z = (x, e) ~
// N([mu; 0], blockdiag(P, S)): sigma points of z mapped to (x, clip(K x + k + e)).
// x_factor (n_x x n_x) and noise_factor (n_u x n_u) are lower factors of P and S.
// points (n_xu x (2 n_xu + 1)) and outputs (same) are scratch; weights for n_xu.
void policy_joint_unscented(const PolicyStep& step, const UtWeights& weights,
                            const double* x_mean, const double* x_factor,
                            const double* noise_factor, double* points, double* outputs,
                            double* joint_factor, double* joint_mean, double* joint_cov);

}  // namespace hgp
