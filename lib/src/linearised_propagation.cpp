// linearised_propagation.cpp - moments of the first-order propagation (linearised_propagation.hpp).
#include "linearised_propagation.hpp"

#include <cstddef>

namespace hgp {

void linearised_moments(int n, int d, bool adds_state, const double* mu, const double* factor,
                        const double* gp_mean, const double* jacobian, double* product, double* mean,
                        double* cov) {
  for (int r = 0; r < n; ++r) mean[r] = adds_state ? mu[r] + gp_mean[r] : gp_mean[r];
  // product = G L (row r contiguous): J L, plus the first n rows of L for a mode's dynamics.
  for (int r = 0; r < n; ++r) {
    const double* gradient = jacobian + size_t(r) * d;
    double* row = product + size_t(r) * d;
    for (int c = 0; c < d; ++c) {
      const double* column = factor + size_t(c) * d;  // L(c.., c)
      double sum = adds_state && r >= c ? column[r] : 0.0;
      for (int k = c; k < d; ++k) sum += gradient[k] * column[k];
      row[c] = sum;
    }
  }
  for (int r = 0; r < n; ++r)
    for (int s = 0; s <= r; ++s) {
      const double* a = product + size_t(r) * d;
      const double* b = product + size_t(s) * d;
      double sum = 0;
      for (int c = 0; c < d; ++c) sum += a[c] * b[c];
      cov[size_t(s) * n + r] = cov[size_t(r) * n + s] = sum;
    }
}

}  // namespace hgp
