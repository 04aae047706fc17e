// linearised_propagation.cpp - moments of the first-order propagation (linearised_propagation.hpp).
#include "linearised_propagation.hpp"

#include <cstddef>

namespace hgp {

void linearised_moments(int n, int d, bool adds_state, const double* mu, const double* factor,
                        const double* gp_mean, const double* jacobian, double* product, double* mean,
                        double* cov) {
  for (int r = 0; r < n; ++r) mean[r] = adds_state ? mu[r] + gp_mean[r] : gp_mean[r];
  // product = (G L)^T (d x n, row c holding column c of G L for every output r):
  // J L, plus the first n rows of L for a mode's dynamics. Loops whose innermost index
  // runs over the outputs, contiguous, so they vectorise.
  for (int c = 0; c < d; ++c) {
    double* row = product + size_t(c) * n;
    const double* column = factor + size_t(c) * d;  // L(c.., c)
    for (int r = 0; r < n; ++r) row[r] = adds_state && r >= c ? column[r] : 0.0;
    for (int k = c; k < d; ++k) {
      const double l = column[k];
      const double* gradient = jacobian + size_t(k) * n;  // d mean / dx_k of every output
      for (int r = 0; r < n; ++r) row[r] += gradient[r] * l;
    }
  }
  for (int i = 0; i < n * n; ++i) cov[i] = 0;
  for (int c = 0; c < d; ++c) {
    const double* row = product + size_t(c) * n;
    for (int r = 0; r < n; ++r) {
      const double a = row[r];
      double* out = cov + size_t(r) * n;
      for (int s = 0; s < n; ++s) out[s] += a * row[s];
    }
  }
}

}  // namespace hgp
