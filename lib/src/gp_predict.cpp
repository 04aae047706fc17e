// gp_predict.cpp - batched sparse GP prediction: scratch layout, then the active path's kernel.
#include "gp_predict.hpp"

#include "padding.hpp"

namespace hgp {

size_t gp_predict_scratch_bytes(int n_in, int m, int max_points, int n_out) {
  const size_t p = size_t(padded_points(max_points));
  return aligned_bytes<double>(size_t(n_in) * p)     // centred queries (P x n_in)
         + aligned_bytes<double>(size_t(n_in) * m)   // D^2 (z - c)
         + aligned_bytes<double>(n_in)               // 1 / lengthscale
         + aligned_bytes<double>(p)                  // -|q|^2 / 2
         + aligned_bytes<double>(m)                  // -|z|^2 / 2
         + aligned_bytes<double>(size_t(m) * p)      // kernel, then the solves in place
         + aligned_bytes<double>(m)                  // 1 / diagonal of L_uu, then of L_B
         + aligned_bytes<double>(p) * 3              // mean row, |V|^2 and |W|^2 accumulators
         + aligned_bytes<double>(p)                  // shared kernel: point weights
         + aligned_bytes<double>(size_t(m) * p)      //   weighted whitened kernel
         + aligned_bytes<double>(size_t(m) * m)      //   Gram matrix
         + aligned_bytes<double>(size_t(n_out) * p); // per-point variances (gp_predict_expected)
}

bool gp_predict(const GpView& gp, const double* queries, int n_points, bool include_noise,
                double* mean, double* variance, ScratchArena& scratch, int n_variance_points) {
  return gp_predict_on(active_kernels(), gp, queries, n_points, include_noise, mean, variance,
                       scratch, n_variance_points);
}

namespace {

// Pushes gp_predict's arrays; false when scratch is too small.
bool push_arrays(ScratchArena& scratch, int n_in, int m, int padded, GpPredictArrays* a) {
  a->centred_queries = scratch.push<double>(size_t(n_in) * padded);
  a->weighted_inducing = scratch.push<double>(size_t(n_in) * m);
  a->inverse_lengthscale = scratch.push<double>(n_in);
  a->query_half_norm = scratch.push<double>(padded);
  a->inducing_half_norm = scratch.push<double>(m);
  a->kernel = scratch.push<double>(size_t(m) * padded);
  a->inverse_diagonal = scratch.push<double>(m);
  a->row = scratch.push<double>(padded);
  a->accumulator = scratch.push<double>(padded);
  a->accumulator_w = scratch.push<double>(padded);
  a->point_weight = scratch.push<double>(padded);
  a->weighted_kernel = scratch.push<double>(size_t(m) * padded);
  a->gram = scratch.push<double>(size_t(m) * m);
  return a->gram != nullptr;  // a failed push fails every later one
}

}  // namespace

bool gp_predict_on(const KernelTable& kernels, const GpView& gp, const double* queries,
                   int n_points, bool include_noise, double* mean, double* variance,
                   ScratchArena& scratch, int n_variance_points) {
  const int n_var = n_variance_points < 0 || n_variance_points > n_points ? n_points : n_variance_points;
  const int padded = padded_points(n_points);  // rows of the kernel (padding: the centre)
  ScratchScope scope(scratch);
  GpPredictArrays arrays;
  if (!push_arrays(scratch, gp.n_in, gp.n_inducing, padded, &arrays)) return false;
  kernels.gp_predict(gp, queries, n_points, padded, 0, include_noise, mean, variance, n_var, arrays);
  return true;
}

bool gp_predict_expected(const GpView& gp, const double* queries, int n_points, int sigma_pairs,
                         const double* weights, bool include_noise, double* mean,
                         double* expected_variance, ScratchArena& scratch) {
  return gp_predict_expected_on(active_kernels(), gp, queries, n_points, sigma_pairs, weights,
                                include_noise, mean, expected_variance, scratch);
}

bool gp_predict_expected_on(const KernelTable& kernels, const GpView& gp, const double* queries,
                            int n_points, int sigma_pairs, const double* weights, bool include_noise,
                            double* mean, double* expected_variance, ScratchArena& scratch) {
  if (sigma_pairs > 0 && n_points != 2 * sigma_pairs + 1) sigma_pairs = 0;
  int n_var = n_points;  // the points up to the last with a weight
  while (n_var > 0 && weights[n_var - 1] == 0) --n_var;
  const int padded = padded_points(n_points);
  ScratchScope scope(scratch);
  GpPredictArrays arrays;
  if (!push_arrays(scratch, gp.n_in, gp.n_inducing, padded, &arrays)) return false;
  if (gp.shared_variance_form) {
    kernels.gp_predict_shared(gp, queries, n_points, padded, sigma_pairs, weights, n_var,
                              include_noise, mean, expected_variance, arrays);
    return true;
  }
  double* variance = scratch.push<double>(size_t(gp.n_out) * n_points);
  if (!variance) return false;
  kernels.gp_predict(gp, queries, n_points, padded, sigma_pairs, include_noise, mean, variance,
                     n_var, arrays);
  // The UT's weights (w_0, w, w, ...) as ut_expectation groups them: w_0 v_0 + w sum v_p.
  bool ut_like = true;
  for (int p = 2; p < n_var; ++p) ut_like &= weights[p] == weights[1];
  for (int d = 0; d < gp.n_out; ++d) {
    double sum = 0;
    for (int p = 1; p < n_var; ++p)
      sum += ut_like ? variance[size_t(p) * gp.n_out + d] : weights[p] * variance[size_t(p) * gp.n_out + d];
    const double first = n_var > 0 ? weights[0] * variance[d] : 0.0;
    expected_variance[d] = ut_like && n_var > 1 ? first + weights[1] * sum : first + sum;
  }
  return true;
}

size_t gp_linearise_scratch_bytes(int n_in, int m, int n_out) {
  const size_t padded = size_t(padded_points(m)), outputs = size_t(padded_points(n_out));
  return aligned_bytes<double>(size_t(n_in) * padded) + aligned_bytes<double>(padded) * 2 + aligned_bytes<double>(m) +
         aligned_bytes<double>(size_t(m) * outputs) * 2 + aligned_bytes<double>(2 * outputs);
}

namespace {
inline size_t triangle(int m) { return size_t(m) * (m + 1) / 2; }
inline bool has_factors_by_output(const GpView& gp) { return gp.n_inducing <= kFactorsByOutputMaxInducing; }
}  // namespace

size_t linearise_arrays_doubles(const GpView& gp) {
  const size_t by_input = size_t(padded_points(gp.n_inducing)) * gp.n_in * gp.n_out;
  const size_t inverse_lengthscales = size_t(padded_points(gp.n_in)) * gp.n_out;
  if (!has_factors_by_output(gp)) return by_input + inverse_lengthscales;
  const size_t outputs = size_t(padded_points(gp.n_out));
  return by_input + inverse_lengthscales + (2 * triangle(gp.n_inducing) + 2 * size_t(gp.n_inducing)) * outputs;
}

void derive_linearise_arrays(GpView* gp, double* memory) {
  const int n_in = gp->n_in, m = gp->n_inducing, padded = padded_points(m), n_out = gp->n_out;
  for (int d = 0; d < n_out; ++d) {
    const double* inducing = gp->inducing + size_t(d) * n_in * m;
    double* rows = memory + size_t(d) * n_in * padded;
    for (int i = 0; i < n_in; ++i)
      for (int j = 0; j < padded; ++j)
        rows[size_t(i) * padded + j] = j < m ? inducing[size_t(j) * n_in + i] : 0.0;
  }
  gp->inducing_by_input = memory;
  // The kernels' own 1.0 / lengthscale, the same bits, once instead of at every call.
  const int inputs = padded_points(n_in);
  double* inverse_lengthscale = memory + size_t(padded) * n_in * n_out;
  for (int d = 0; d < n_out; ++d)
    for (int i = 0; i < inputs; ++i)
      inverse_lengthscale[size_t(d) * inputs + i] = i < n_in ? 1.0 / gp->lengthscale[size_t(d) * n_in + i] : 0.0;
  gp->inverse_lengthscale_by_output = inverse_lengthscale;
  if (!has_factors_by_output(*gp)) return;
  const int outputs = padded_points(n_out);
  double* factors = inverse_lengthscale + size_t(inputs) * n_out;
  double* inverse_diagonal = factors + 2 * triangle(m) * outputs;
  for (int f = 0; f < 2; ++f)
    for (int i = 0; i < m; ++i)
      for (int d = 0; d < outputs; ++d) {
        const double* l = d < n_out ? (f == 0 ? gp->chol_kuu : gp->chol_b) + size_t(d) * m * m : nullptr;
        for (int j = 0; j <= i; ++j)
          factors[(f * triangle(m) + triangle(i) + j) * outputs + d] =
              l ? l[size_t(j) * m + i] : (i == j ? 1.0 : 0.0);
        inverse_diagonal[(size_t(f) * m + i) * outputs + d] = l ? 1.0 / l[size_t(i) * m + i] : 1.0;
      }
  gp->factors_by_output = factors;
  gp->inverse_diagonal_by_output = inverse_diagonal;
}

bool gp_linearise(const GpView& gp, const double* x, bool include_noise, double* mean,
                  double* jacobian, int jacobian_stride, double* variance, ScratchArena& scratch) {
  return gp_linearise_on(active_kernels(), gp, x, include_noise, mean, jacobian, jacobian_stride, variance,
                         scratch);
}

bool gp_linearise_on(const KernelTable& kernels, const GpView& gp, const double* x, bool include_noise,
                     double* mean, double* jacobian, int jacobian_stride, double* variance,
                     ScratchArena& scratch) {
  const int m = gp.n_inducing;
  ScratchScope scope(scratch);
  GpLineariseArrays arrays;
  arrays.offsets = scratch.push<double>(size_t(gp.n_in) * padded_points(m));
  arrays.kernel = scratch.push<double>(padded_points(m));
  arrays.weighted_kernel = scratch.push<double>(padded_points(m));
  arrays.kernel_by_output = scratch.push<double>(size_t(m) * padded_points(gp.n_out));
  arrays.weighted_by_output = scratch.push<double>(size_t(m) * padded_points(gp.n_out));
  arrays.norms_by_output = scratch.push<double>(2 * size_t(padded_points(gp.n_out)));
  arrays.inverse_diagonal = scratch.push<double>(m);
  if (!arrays.inverse_diagonal) return false;  // a failed push fails every later one
  kernels.gp_linearise(gp, x, include_noise, mean, jacobian, jacobian_stride, variance, arrays);
  return true;
}

double gp_linearise_flops(const GpView& gp, bool with_variance) {
  const double m = gp.n_inducing, n_in = gp.n_in;
  // Per output: the scaled offsets and their norms (5 per coordinate and inducing point),
  // the exp, the weights' products and sum (3), the Jacobian's multiply-adds (2 per
  // coordinate and point); the variance: two substitutions (m^2 each) and their norms.
  double per_output = 5 * n_in * m + 4 * m + 2 * n_in * m;
  if (with_variance) per_output += 2 * m * m + 4 * m;
  return per_output * gp.n_out;
}

double gp_predict_flops(const GpView& gp, int n_points, bool with_variance, int n_variance_points) {
  const double pv = n_variance_points < 0 || n_variance_points > n_points ? n_points : n_variance_points;
  const double m = gp.n_inducing, n_in = gp.n_in, p = n_points;
  // Shared: centring the queries. Per output: query norms (3 per coordinate), centring
  // and scaling the inducing points by D and D^2 (3 per coordinate) and their norms (2),
  // the GEMM, per kernel entry the norms' sum, the GEMM's final add and the exp (the
  // signal variance is folded into the exp's table), mean GEMV; variance: two triangular
  // solves (m^2 each per point) and two norms.
  double per_output = 3 * n_in * p + 5 * n_in * m + 2 * m * n_in * p + 3 * m * p + 2 * m * p;
  if (with_variance) per_output += 2 * m * m * pv + 4 * m * pv;
  return n_in * p + per_output * gp.n_out;
}

double gp_predict_expected_flops(const GpView& gp, int n_points, int n_variance_points) {
  if (!gp.shared_variance_form)
    return gp_predict_flops(gp, n_points, true, n_variance_points) + 2.0 * gp.n_out * n_variance_points;
  const double m = gp.n_inducing, n_in = gp.n_in, p = n_points, pv = n_variance_points;
  // One kernel (as one output of gp_predict), the means (a multiply-add per kernel entry
  // and output), one triangular solve, the weighted copy, the Gram matrix's lower
  // triangle over the points (to a multiple of 8), and m^2 per output for the trace.
  const double rows = double(padded_points(n_variance_points));
  const double kernel = 3 * n_in * p + 5 * n_in * m + 2 * m * n_in * p + 3 * m * p;
  return n_in * p + kernel + 2 * m * p * gp.n_out + m * m * pv + m * rows +
         m * (m + 1) * rows + 2 * m * m * gp.n_out;
}

}  // namespace hgp
