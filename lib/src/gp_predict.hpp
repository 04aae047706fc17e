// gp_predict.hpp - sparse GP prediction (FITC/VFE predictive equations; the exact GP
// is the case whose inducing points are its training inputs), all outputs of one GP
// at a batch of query points (typically the 2n+1 sigma points of a UT).
//
// Per output d (model_spec.hpp):
//   mean_d(x) = output_mean[d] + k_d(x)^T weights_d
//   var_d(x)  = signal_var[d] - |L_uu^-1 k_d(x)|^2 + |L_B^-1 L_uu^-1 k_d(x)|^2 (+ noise_var[d])
// The SE-ARD squared distances are d2 = |D q|^2 + |D z|^2 - 2 (D^2 z)^T q with D =
// diag(1 / lengthscale_d), everything centred on the first query point (which keeps the
// sum from cancelling badly), clamped at 0; per output one GEMM of the centred, unscaled
// queries (points x n_in, shared by all outputs) against D^2 (z - c) adds the inner
// products to the norms. The exp is gp_predict's own vectorised one (signal_var exp(x)
// within 2.2 ulp, the same bits in every build; 0 where x < -708). The two triangular
// solves are done for all points at once: the kernel is kept transposed (points x
// inducing) so each forward-substitution step is one contiguous vector operation across
// the points (a hand-written TRSM, blocked over rows of the factor, multiplying by the
// reciprocals of its diagonal; Eigen's TRSM is ~4x slower at m = 64).
#pragma once

#include <cstddef>

#include "arena.hpp"
#include "model_view.hpp"

namespace hgp {

// Scratch bytes gp_predict needs for a GP with n_in inputs and m inducing points at
// up to max_points query points.
size_t gp_predict_scratch_bytes(int n_in, int m, int max_points);

// queries (n_in x n_points) column-major; mean (n_out x n_points); variance
// (n_out x n_points) or nullptr to skip the (dominant) variance cost. Variances are
// clamped at 0 before the noise is added; include_noise adds noise_var (the
// predictive variance of an observation, DESIGN §4 lesson 1). Returns false only
// when scratch is too small (a sizing bug). Allocates nothing.
// n_variance_points >= 0 computes the variance of the first n_variance_points queries
// only (the rest of variance is left untouched); -1 = all.
bool gp_predict(const GpView& gp, const double* queries, int n_points, bool include_noise,
                double* mean, double* variance, ScratchArena& scratch,
                int n_variance_points = -1);

// Floating-point operations of one gp_predict call, counted analytically (a multiply-
// add is 2, an exp 1): for the benchmark's GFLOP/s.
// n_variance_points: as for gp_predict (-1 = all, 0 = none).
double gp_predict_flops(const GpView& gp, int n_points, bool with_variance,
                        int n_variance_points = -1);

}  // namespace hgp
