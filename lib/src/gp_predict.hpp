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
// reciprocals of its diagonal; faster than Eigen's at these sizes, BENCHMARKS.md section 12).
#pragma once

#include <cstddef>

#include "arena.hpp"
#include "kernel_table.hpp"
#include "model_view.hpp"

namespace hgp {

// Scratch bytes gp_predict and gp_predict_expected need for a GP with n_in inputs, m
// inducing points and n_out outputs at up to max_points query points.
size_t gp_predict_scratch_bytes(int n_in, int m, int max_points, int n_out = 1);

// queries (n_in x n_points) column-major; mean (n_out x n_points); variance
// (n_out x n_points) or nullptr to skip the (dominant) variance cost. Variances are
// clamped at 0 before the noise is added; include_noise adds noise_var (the
// predictive variance of an observation, docs/DESIGN.md §4 lesson 1). Returns false only
// when scratch is too small (a sizing bug). Allocates nothing.
// n_variance_points >= 0 computes the variance of the first n_variance_points queries
// only (the rest of variance is left untouched); -1 = all.
bool gp_predict(const GpView& gp, const double* queries, int n_points, bool include_noise,
                double* mean, double* variance, ScratchArena& scratch,
                int n_variance_points = -1);
// The same on a given instruction-set path (gp_predict takes active_kernels()): every
// path computes the same bits (tests compare them).
bool gp_predict_on(const KernelTable& kernels, const GpView& gp, const double* queries,
                   int n_points, bool include_noise, double* mean, double* variance,
                   ScratchArena& scratch, int n_variance_points = -1);

// Means at every query (as gp_predict) and, per output, the weighted sum of the predictive
// variances, expected_variance[d] = sum_p weights[p] var_d(x_p) (n_out; the UT
// expectation for its mean weights), noise included when include_noise. Points after
// the last non-zero weight cost no variance work (the centre-point variance: weights
// 1, 0, 0, ...). A GP with a shared kernel (shared_kernel.hpp) takes one solve per point
// and one Gram matrix for all outputs, and clamps the expected latent variance at 0;
// otherwise each point's variance is computed and clamped as gp_predict does.
// sigma_pairs > 0 says the queries are a UT's sigma points (centre, centre + delta_i,
// centre - delta_i, i = 1..sigma_pairs, ut_sigma_points' order): the kernel is evaluated
// at centre -+ delta_i exactly symmetric, which halves its inner products (and differs
// from the minus points as given by their rounding, ~1 ulp).
bool gp_predict_expected(const GpView& gp, const double* queries, int n_points, int sigma_pairs,
                         const double* weights, bool include_noise, double* mean,
                         double* expected_variance, ScratchArena& scratch);
bool gp_predict_expected_on(const KernelTable& kernels, const GpView& gp, const double* queries,
                            int n_points, int sigma_pairs, const double* weights, bool include_noise,
                            double* mean, double* expected_variance, ScratchArena& scratch);

// The first-order view of a GP at one point x (n_in): the mean (n_out), its Jacobian
// d mean_d / d x_i (n_in rows of jacobian_stride >= n_out doubles: row i is the derivative
// of every output by x_i, then zeros to the stride) and, when variance is not nullptr, the
// predictive variance (n_out, noise included when include_noise): the mean and variance are
// gp_predict's at x bit for bit. For the linearised propagation (HGP_PROPAGATE_LINEARISED):
// one kernel evaluation per output instead of one per sigma point. Returns false only when
// scratch is too small.
size_t gp_linearise_scratch_bytes(int n_in, int m, int n_out);
// GpView's derived arrays for gp_linearise (inducing_by_input, inverse_lengthscale_by_output,
// and factors_by_output with its inverse diagonals up to this many inducing points: above,
// the substitutions run one output at a time): their doubles, and the arrays computed into
// memory (at load).
constexpr int kFactorsByOutputMaxInducing = 64;
size_t linearise_arrays_doubles(const GpView& gp);
void derive_linearise_arrays(GpView* gp, double* memory);
bool gp_linearise(const GpView& gp, const double* x, bool include_noise, double* mean,
                  double* jacobian, int jacobian_stride, double* variance, ScratchArena& scratch);
bool gp_linearise_on(const KernelTable& kernels, const GpView& gp, const double* x, bool include_noise,
                     double* mean, double* jacobian, int jacobian_stride, double* variance,
                     ScratchArena& scratch);
// Its floating-point operations, counted as gp_predict_flops counts.
double gp_linearise_flops(const GpView& gp, bool with_variance);

// Floating-point operations of one gp_predict call, counted analytically (a multiply-
// add is 2, an exp 1): for the benchmark's GFLOP/s.
// n_variance_points: as for gp_predict (-1 = all, 0 = none).
double gp_predict_flops(const GpView& gp, int n_points, bool with_variance,
                        int n_variance_points = -1);
// The same for gp_predict_expected with the variance over the first n_variance_points.
double gp_predict_expected_flops(const GpView& gp, int n_points, int n_variance_points);

}  // namespace hgp
