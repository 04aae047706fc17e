// linearised_propagation.hpp - the first-order (extended Kalman filter) propagation of a
// Gaussian N(mu, L L^T) over xu = [x; u] (d) through a GP's mean, for
// HGP_PROPAGATE_LINEARISED: y = g(xu) ~ g(mu) + G (xu - mu), so
//   E y = g(mu),   Cov y = (G L)(G L)^T  (+ the GP's predictive variance at mu, by the caller),
// with g = x + f (a mode's dynamics: G = [I 0] + J) or g = r (a reset map: G = J), J the
// GP mean's Jacobian at mu (gp_linearise). Exact when the mean is linear over the
// component's spread; where it curves, the UT's sigma points see the curvature and this
// does not (README: the propagation's accuracy on both experiments).
#pragma once

#include <cstddef>

#include "padding.hpp"

namespace hgp {

// mean (n) and cov (n x n, symmetric PSD by construction) of y. factor: L (d x d lower,
// column-major); gp_mean (n) and jacobian (d rows of padded_points(n), 64-byte aligned: row k
// is d mean / dx_k of every output, then zeros, as gp_linearise writes it) at mu; scratch:
// linearised_moments_scratch(n, d) doubles, 64-byte aligned.
// Computed by the active kernel path (kernel_table.hpp): as G L by columns of L, then
// (G L)(G L)^T's lower triangle row by row, mirrored, every entry summed in ascending index.
void linearised_moments(int n, int d, bool adds_state, const double* mu, const double* factor,
                        const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                        double* cov);

// Doubles of scratch linearised_moments needs: d + n rows of the outputs padded.
inline size_t linearised_moments_scratch(size_t n, size_t d) { return (d + n) * size_t(padded_points(int(n))); }
// Doubles of its Jacobian: d rows of the outputs padded.
inline size_t linearised_jacobian_doubles(size_t n, size_t d) { return d * size_t(padded_points(int(n))); }

}  // namespace hgp
