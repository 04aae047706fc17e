// gp_reference.hpp - the sparse GP's predictive equations (model_spec.hpp) evaluated
// directly, one output at one point: a kernel vector and two triangular solves with
// Eigen. The reference gp_predict's batched GEMM/TRSM path is checked against, in the
// tests and in hgp-bench gp.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>

#include "model_spec.hpp"
#include "model_view.hpp"

namespace hgp_test {

// Mean and variance (without the noise, clamped at 0) of output d of gp at x (n_in).
inline void direct_gp_predict(const hgp::GpView& g, const double* x, int d, double* mean, double* var) {
  const int n_in = g.n_in, m = g.n_inducing;
  Eigen::VectorXd k(m);
  const double* z = g.inducing + size_t(d) * n_in * m;
  const double* lengthscale = g.lengthscale + size_t(d) * n_in;
  for (int j = 0; j < m; ++j) {
    double s = 0;
    for (int i = 0; i < n_in; ++i) {
      const double t = (x[i] - z[size_t(j) * n_in + i]) / lengthscale[i];
      s += t * t;
    }
    k[j] = g.signal_var[d] * std::exp(-0.5 * s);
  }
  const Eigen::Map<const Eigen::MatrixXd> l_uu(g.chol_kuu + size_t(d) * m * m, m, m);
  const Eigen::Map<const Eigen::MatrixXd> l_b(g.chol_b + size_t(d) * m * m, m, m);
  const Eigen::Map<const Eigen::VectorXd> w(g.weights + size_t(d) * m, m);
  *mean = g.output_mean[d] + k.dot(w);
  const Eigen::VectorXd v = l_uu.triangularView<Eigen::Lower>().solve(k);
  const Eigen::VectorXd t = l_b.triangularView<Eigen::Lower>().solve(v);
  *var = std::max(0.0, g.signal_var[d] - v.squaredNorm() + t.squaredNorm());
}

// Random GP arrays with distinct per-output lengthscales and inducing points, and random
// lower-triangular factors (not a trained GP: the equations hold for any factors).
inline hgp::GpSpec random_gp_spec(int n_in, int n_out, int m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  hgp::GpSpec g;
  g.n_in = n_in;
  g.n_out = n_out;
  g.n_inducing = m;
  for (int d = 0; d < n_out; ++d) {
    g.output_mean.push_back(u(rng));
    g.signal_var.push_back(1.0 + 0.5 * u(rng));
    g.noise_var.push_back(1e-3 * (2 + u(rng)));
    for (int i = 0; i < n_in; ++i) g.lengthscale.push_back(1.0 + 0.7 * u(rng));
  }
  for (int k = 0; k < n_in * m * n_out; ++k) g.inducing.push_back(2 * u(rng));
  for (int k = 0; k < m * n_out; ++k) g.weights.push_back(u(rng));
  for (auto* factor : {&g.chol_kuu, &g.chol_b}) {
    factor->assign(size_t(m) * m * n_out, 0.0);
    for (int d = 0; d < n_out; ++d)
      for (int c = 0; c < m; ++c)
        for (int r = c; r < m; ++r)
          (*factor)[size_t(d) * m * m + size_t(c) * m + r] = r == c ? 1.5 + 0.3 * u(rng) : 0.1 * u(rng);
  }
  return g;
}


}  // namespace hgp_test
