// expected_cost.hpp - closed-form moments of a planner's cost under a Gaussian, summed
// over a mixture by the caller (rollout.cpp), for hgp_cost (hgp.h):
//   quadratic   c(z) = (z - z*)' M (z - z*)                 z ~ N(m, S), r = m - z*
//     E c   = tr(M S) + r' M r
//     Var c = 2 tr(M S M S) + 4 r' M S M r
//   saturating  c(x) = 1 - exp(-(x - x*)' W (x - x*) / 2)   (PILCO's)
//     g(W)  = E exp(-(x - x*)' W (x - x*) / 2) = |I + S W|^(-1/2) exp(-r' W (I + S W)^-1 r / 2)
//     E c   = 1 - g(W),   E c^2 = 1 - 2 g(W) + g(2 W)
// Matrices are symmetric, so row- and column-major coincide. Plain loops over the
// caller's scratch: nothing allocates.
#pragma once

#include <cstddef>

namespace hgp {

// Doubles of scratch the functions below need for dimension d.
inline size_t expected_cost_scratch(size_t d) { return 2 * d * d + 2 * d; }

// E c and E c^2 of the quadratic cost, d-dimensional.
void quadratic_cost_moments(int d, const double* mean, const double* cov, const double* target,
                            const double* weight, double* scratch, double* first, double* second);

// E c and E c^2 of the saturating cost, n-dimensional. False if I + S W is singular
// (it is not for S and W PSD; a NaN says so).
bool saturating_cost_moments(int n, const double* mean, const double* cov, const double* target,
                             const double* weight, double* scratch, double* first, double* second);

}  // namespace hgp
