// gp_kernels.cpp - gp_predict's arithmetic (gp_predict.hpp), compiled once per
// instruction set (kernel_table.hpp). Every operation is the same IEEE operation in
// every lane and path (no FMA, fixed order), so all paths compute the same bits.
#include <cstddef>
#include <cstring>

#include "kernel_path.hpp"
#include "padding.hpp"
#include "simd.hpp"

namespace hgp {
namespace HGP_ISA_NAMESPACE {
namespace {

using simd::V;
using simd::W;

// 2^(j / 16), j = 0 .. 15, rounded to nearest (from 200-bit values; each within 0.5 ulp).
alignas(64) constexpr double kExp2Sixteenths[16] = {
    1.0,                1.0442737824274138, 1.0905077326652577, 1.1387886347566916,
    1.189207115002721,  1.241857812073484,  1.2968395546510096, 1.3542555469368927,
    1.4142135623730951, 1.4768261459394993, 1.5422108254079407, 1.6104903319492543,
    1.681792830507429,  1.7562521603732995, 1.8340080864093424, 1.9152065613971474};

// scale * exp(x) lane by lane for x <= 0, and 0 below -708 (where exp is below
// 3.3e-308, so no subnormal ever reaches the solves); table[j] = scale * 2^(j / 16).
// x = (16 a + j) ln(2) / 16 + r with |r| <= ln(2) / 32 (Cody-Waite with fdlibm's split of
// ln 2; 16 a + j rounded to nearest by the 1.5 * 2^52 trick, which leaves it in the low
// bits of the significand), then scale exp(x) = 2^a (t + t (exp(r) - 1)), t = table[j],
// exp(r) - 1 by its Taylor polynomial of degree 7 (truncation < 2e-18 relative). Error
// against the exact value (long double expl, 1.6e6 arguments): <= 1.04 ulp for scale 1,
// <= 2.2 ulp with a scale; exactly scale at 0. Only IEEE multiplies and adds, so every
// path computes the same bits. (Below -708 the intermediate values are garbage that the
// final select discards; none is subnormal.)
inline V scaled_exp_nonpositive(V x, const double* __restrict table) {
  constexpr double kMin = -708.0, kSixteenLog2e = 16 * 1.4426950408889634074;
  constexpr double kLn2HiBy16 = 6.93147180369123816490e-01 / 16;  // 32 significant bits
  constexpr double kLn2LoBy16 = 1.90821492927058770002e-10 / 16;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52
  const V k = x * kSixteenLog2e + kRound;
  const V n = k - kRound;                             // 16 a + j, |n| <= 16340
  const V r = (x - n * kLn2HiBy16) - n * kLn2LoBy16;  // n kLn2HiBy16 is exact
  V p = r * (1.0 / 5040.0) + (1.0 / 720.0);
  p = p * r + (1.0 / 120.0);
  p = p * r + (1.0 / 24.0);
  p = p * r + (1.0 / 6.0);
  p = p * r + 0.5;
  p = p * r + 1.0;
  const V expm1_r = p * r;
  const simd::VI bits = simd::bits(k);  // low bits: n in two's complement
  const V t = simd::lookup16(table, simd::and_bits(bits, 15));
  // 2^a from the exponent field: a = n >> 4 (the shift's top bits fall off in << 52).
  const V two_to_a = simd::from_bits(simd::shift_left(simd::add_bits(simd::shift_right(bits, 4), 1023), 52));
  return simd::zero_if_lt(x, simd::set1(kMin), (t * expm1_r + t) * two_to_a);
}

// Rows i0 .. i0 + R - 1 of the forward substitution for G vectors of points (x: the
// first point's row 0, rows `stride` apart): R x G independent accumulators, so the
// subtraction chains (one per row and vector) overlap and each loaded vector of
// earlier rows serves R rows. Every row sums in ascending j exactly as the textbook
// substitution, so the blocking changes no result.
template <int G, int R>
inline void solve_rows(const double* __restrict l, const double* __restrict inverse_diagonal, int m,
                       int i0, double* __restrict x, int stride, V* __restrict nv) {
  V acc[R][G];
  #pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    const double* xi = x + size_t(i0 + r) * stride;
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) acc[r][g] = simd::load(xi + g * W);
  }
  for (int j = 0; j < i0; ++j) {
    const double* xj = x + size_t(j) * stride;
    const double* lj = l + size_t(j) * m + i0;  // L(i0 .. i0 + R - 1, j)
    V y[G];
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) y[g] = simd::load(xj + g * W);
    #pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const double c = lj[r];
      #pragma GCC unroll 16
      for (int g = 0; g < G; ++g) acc[r][g] -= c * y[g];
    }
  }
  #pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {  // the triangle inside the block, then the scaling by 1 / L(i, i)
    #pragma GCC unroll 16
    for (int s = 0; s < r; ++s) {
      const double c = l[size_t(i0 + s) * m + i0 + r];
      #pragma GCC unroll 16
      for (int g = 0; g < G; ++g) acc[r][g] -= c * acc[s][g];
    }
    const double inverse = inverse_diagonal[i0 + r];
    double* xi = x + size_t(i0 + r) * stride;
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) {
      acc[r][g] *= inverse;
      simd::store(xi + g * W, acc[r][g]);
      nv[g] += acc[r][g] * acc[r][g];
    }
  }
}

// Vector registers the solve's R x G accumulators may take (of 32 with AVX-512, else 16).
constexpr int kAccumulators = W == 8 ? 16 : 8;

// G vectors of rows of X starting at x: see solve_lower_rows.
template <int G>
void solve_lower_group(const double* l, const double* inverse_diagonal, int m, double* x, int stride,
                       double* norm) {
  constexpr int R = kAccumulators / G > 1 ? kAccumulators / G : 1;
  V nv[G];
  for (int g = 0; g < G; ++g) nv[g] = simd::load(norm + g * W);
  int i0 = 0;
  for (; i0 + R <= m; i0 += R) solve_rows<G, R>(l, inverse_diagonal, m, i0, x, stride, nv);
  for (; i0 < m; ++i0) solve_rows<G, 1>(l, inverse_diagonal, m, i0, x, stride, nv);
  for (int g = 0; g < G; ++g) simd::store(norm + g * W, nv[g]);
}

// X <- X L^-T in place for the first `rows` rows of X (P x m, column-major, P =
// `padded` rows, 64-byte aligned columns) and L (m x m lower, column-major): for every
// row x of X (one query point) the forward substitution L y = x with sums in ascending
// j, vectorised across the points and blocked over the rows of L (see solve_rows); the
// division by L(i, i) is a multiplication by its reciprocal (scratch: m doubles), which
// keeps the division's latency out of the dependency chain from row to row and its
// throughput (a fraction of the multiplier's) out of the loop. Adds |y|^2 of every row
// to norm (P, aligned).
void solve_lower_rows(const double* l, int m, double* x, int padded, int rows, double* norm,
                      double* inverse_diagonal) {
  if (rows <= 0) return;
  for (int i = 0; i < m; ++i) inverse_diagonal[i] = 1.0 / l[size_t(i) * m + i];
  constexpr int kGroup = 4;
  int b = 0;
  const int blocks = (rows + W - 1) / W;
  const double* r = inverse_diagonal;
  for (; b + kGroup <= blocks; b += kGroup)
    solve_lower_group<kGroup>(l, r, m, x + b * W, padded, norm + b * W);
  for (; b + 2 <= blocks; b += 2) solve_lower_group<2>(l, r, m, x + b * W, padded, norm + b * W);
  for (; b < blocks; ++b) solve_lower_group<1>(l, r, m, x + b * W, padded, norm + b * W);
}

// kernel (P x m) += q (P x n_in) z (n_in x m), all column-major: each entry sums its
// n_in products in ascending order onto what it holds. Tiles of JB columns x VB vectors
// share the loaded vectors of q and the broadcast entries of z.
template <int JB, int VB>
inline void add_products_tile(const double* __restrict q, const double* __restrict z, int n_in,
                              int padded, int j0, int v0, double* __restrict kernel) {
  V acc[JB][VB];
  for (int jb = 0; jb < JB; ++jb)
    for (int vb = 0; vb < VB; ++vb) acc[jb][vb] = simd::load(kernel + size_t(j0 + jb) * padded + (v0 + vb) * W);
  for (int i = 0; i < n_in; ++i) {
    V qv[VB];
    for (int vb = 0; vb < VB; ++vb) qv[vb] = simd::load(q + size_t(i) * padded + (v0 + vb) * W);
    for (int jb = 0; jb < JB; ++jb) {
      const double zij = z[size_t(j0 + jb) * n_in + i];
      for (int vb = 0; vb < VB; ++vb) acc[jb][vb] += qv[vb] * zij;
    }
  }
  for (int jb = 0; jb < JB; ++jb)
    for (int vb = 0; vb < VB; ++vb) simd::store(kernel + size_t(j0 + jb) * padded + (v0 + vb) * W, acc[jb][vb]);
}

// The first `rows` rows (a multiple of 8) of kernel (P x m) += q z.
void add_products(const double* q, const double* z, int n_in, int padded, int rows, int m, double* kernel) {
  constexpr int JB = 4, VB = 2;
  const int vectors = rows / W;
  int j0 = 0;
  for (; j0 + JB <= m; j0 += JB) {
    int v0 = 0;
    for (; v0 + VB <= vectors; v0 += VB) add_products_tile<JB, VB>(q, z, n_in, padded, j0, v0, kernel);
    for (; v0 < vectors; ++v0) add_products_tile<JB, 1>(q, z, n_in, padded, j0, v0, kernel);
  }
  for (; j0 < m; ++j0) {
    int v0 = 0;
    for (; v0 + VB <= vectors; v0 += VB) add_products_tile<1, VB>(q, z, n_in, padded, j0, v0, kernel);
    for (; v0 < vectors; ++v0) add_products_tile<1, 1>(q, z, n_in, padded, j0, v0, kernel);
  }
}

// row (P) = kernel (P x m) weights (m), the sum in ascending inducing point.
void kernel_times_weights(const double* __restrict kernel, const double* __restrict weights, int padded,
                          int m, double* __restrict row) {
  for (int v = 0; v < padded; v += W) {
    V acc = simd::zero();
    for (int j = 0; j < m; ++j) acc += simd::load(kernel + size_t(j) * padded + v) * weights[j];
    simd::store(row + v, acc);
  }
}

// Queries minus the first (the centre: distances are translation invariant), as points x
// n_in columns shared by all outputs; the padding rows are the centre itself (zero), so
// they stay finite in the solves. With pairs > 0 the queries are a UT's sigma points
// (centre, centre + delta_1..pairs, centre - delta_1..pairs) and the minus rows are the
// plus rows negated exactly, which kernel_of_output uses.
void centre_queries(const double* queries, int n_in, int n_points, int padded, int pairs, double* centred) {
  for (int i = 0; i < n_in; ++i) {
    double* column = centred + size_t(i) * padded;
    for (int p = 0; p < n_points; ++p)
      column[p] = pairs > 0 && p > pairs ? -column[p - pairs] : queries[size_t(p) * n_in + i] - queries[i];
    for (int p = n_points; p < padded; ++p) column[p] = 0;
  }
}

// s.kernel (P x m) = scale exp(-|D (x_p - z_j)|^2 / 2) with output d's lengthscales
// (D = diag(1 / lengthscale)) and inducing inputs, from the centred queries in s.
// -|D (x - z)|^2 / 2 = (-|D q|^2 / 2 - |D z'|^2 / 2) + q^T D^2 z' with q = x - c, z' = z - c;
// the inner products come from one GEMM over the points, or with `pairs` (centre_queries)
// over the centre and plus rows only: a minus row's inner products are the negated ones
// of its plus row.
void kernel_of_output(const GpView& gp, int d, const double* centre, int padded, int pairs,
                      double scale, const GpPredictArrays& s) {
  const int n_in = gp.n_in, m = gp.n_inducing;
  const double* lengthscale = gp.lengthscale + size_t(d) * n_in;
  const double* inducing = gp.inducing + size_t(d) * n_in * m;
  for (int i = 0; i < n_in; ++i) s.inverse_lengthscale[i] = 1.0 / lengthscale[i];
  // -|D q|^2 / 2.
  for (int p = 0; p < padded; ++p) s.query_half_norm[p] = 0;
  for (int i = 0; i < n_in; ++i) {
    const double a = s.inverse_lengthscale[i];
    const double* column = s.centred_queries + size_t(i) * padded;
    for (int p = 0; p < padded; ++p) {
      const double t = column[p] * a;
      s.query_half_norm[p] += t * t;
    }
  }
  for (int p = 0; p < padded; ++p) s.query_half_norm[p] *= -0.5;
  // D z', its squared norms -> -|D z'|^2 / 2, then D^2 z'.
  for (int j = 0; j < m; ++j) {
    double* zj = s.weighted_inducing + size_t(j) * n_in;
    double norm = 0;
    for (int i = 0; i < n_in; ++i) {
      zj[i] = (inducing[size_t(j) * n_in + i] - centre[i]) * s.inverse_lengthscale[i];
      norm += zj[i] * zj[i];
    }
    s.inducing_half_norm[j] = norm * -0.5;
    for (int i = 0; i < n_in; ++i) zj[i] *= s.inverse_lengthscale[i];
  }
  const int rows = pairs > 0 ? padded_points(pairs + 1) : padded;  // of the GEMM
  for (int j = 0; j < m; ++j) {
    double* column = s.kernel + size_t(j) * padded;
    for (int p = 0; p < rows; ++p) column[p] = 0;
  }
  add_products(s.centred_queries, s.weighted_inducing, n_in, padded, rows, m, s.kernel);
  for (int j = 0; j < m; ++j) {
    double* column = s.kernel + size_t(j) * padded;
    const double hz = s.inducing_half_norm[j];
    if (pairs > 0) {
      for (int p = pairs + 1; p <= 2 * pairs; ++p) column[p] = (s.query_half_norm[p] + hz) - column[p - pairs];
      for (int p = 0; p <= pairs; ++p) column[p] = (s.query_half_norm[p] + hz) + column[p];
      for (int p = 2 * pairs + 1; p < padded; ++p) column[p] = s.query_half_norm[p] + hz;  // the centre
    } else {
      for (int p = 0; p < padded; ++p) column[p] = (s.query_half_norm[p] + hz) + column[p];
    }
  }
  // k = scale exp(min(-d2 / 2, 0)) (a NaN distance counts as 0).
  alignas(64) double table[16];
  for (int j = 0; j < 16; ++j) table[j] = kExp2Sixteenths[j] * scale;
  for (size_t v = 0; v < size_t(padded) * m; v += W)
    simd::store(s.kernel + v, scaled_exp_nonpositive(simd::min_zero_nan_zero(simd::load(s.kernel + v)), table));
}

// sum_p a[p] b[p] over `rows` (a multiple of 8) in 8 partial sums added in a fixed order,
// so every vector width gives the same bits.
inline double dot_in_eights(const double* __restrict a, const double* __restrict b, int rows) {
  constexpr int kVectorsPerEight = 8 / W;
  V part[kVectorsPerEight];
  for (int v = 0; v < kVectorsPerEight; ++v) part[v] = simd::zero();
  for (int p = 0; p < rows; p += 8)
    for (int v = 0; v < kVectorsPerEight; ++v)
      part[v] += simd::load(a + p + v * W) * simd::load(b + p + v * W);
  alignas(64) double lanes[8];
  for (int v = 0; v < kVectorsPerEight; ++v) simd::store(lanes + v * W, part[v]);
  return simd::sum_eight(lanes);
}

// out (V vectors of inducing points) = |D (z_j - x)|^2, summed in ascending coordinate,
// and the offsets z_j - x themselves (for the Jacobian); z and offsets: their first
// coordinate, the next `stride` doubles on.
template <int V_>
inline void squared_distances(const double* __restrict z, int stride, const double* __restrict x,
                              const double* __restrict inverse_lengthscale, int n_in, double* __restrict out,
                              double* __restrict offsets) {
  V norm[V_];
  for (int v = 0; v < V_; ++v) norm[v] = simd::zero();
  for (int i = 0; i < n_in; ++i) {
    const double* zi = z + size_t(i) * stride;
    double* oi = offsets + size_t(i) * stride;
    for (int v = 0; v < V_; ++v) {
      const V offset = simd::load(zi + v * W) - x[i];
      simd::store(oi + v * W, offset);
      const V t = offset * inverse_lengthscale[i];
      norm[v] += t * t;
    }
  }
  for (int v = 0; v < V_; ++v) simd::store(out + v * W, norm[v]);
}

// Rows i .. i + R - 1 (R = 1 or 2) of the substitution of every output at once
// (gp_linearise_kernel), G vectors of outputs from lane `first`: R x G independent
// subtraction chains over j < i sharing the loads of y_j; row i + 1 then subtracts its
// j = i term, so every entry still subtracts in ascending j.
template <int G, int R>
inline void substitute_rows(const double* __restrict row, double* y, const double* __restrict inverse,
                            double* __restrict norms, int i, int outputs, int first) {
  static_assert(R == 1 || R == 2, "one or two rows");
  double* yi = y + size_t(i) * outputs + first;
  const double* next_row = row + size_t(i + 1) * outputs + first;  // row i + 1 (row i has i + 1 entries)
  V acc[R][G];
  for (int r = 0; r < R; ++r)
    for (int g = 0; g < G; ++g) acc[r][g] = simd::load(yi + size_t(r) * outputs + g * W);
  const double* yj = y + first;
  const double *lj = row + first, *next_j = next_row;
  for (; yj != yi; yj += outputs, lj += outputs, next_j += outputs) {  // j = 0 .. i - 1
    V yv[G];
    for (int g = 0; g < G; ++g) yv[g] = simd::in_register(simd::load(yj + g * W));
    for (int g = 0; g < G; ++g) acc[0][g] -= simd::load(lj + g * W) * yv[g];
    if (R == 2)
      for (int g = 0; g < G; ++g) acc[R - 1][g] -= simd::load(next_j + g * W) * yv[g];
  }
  for (int r = 0; r < R; ++r) {
    if (r == 1)  // next_j is at j = i
      for (int g = 0; g < G; ++g) acc[r][g] -= simd::load(next_j + g * W) * acc[0][g];
    for (int g = 0; g < G; ++g) {
      acc[r][g] *= simd::load(inverse + size_t(r) * outputs + first + g * W);
      simd::store(yi + size_t(r) * outputs + g * W, acc[r][g]);
      simd::store(norms + first + g * W, simd::load(norms + first + g * W) + acc[r][g] * acc[r][g]);
    }
  }
}

// substitute_rows over every vector of outputs.
template <int R>
inline void substitute_rows_all(const double* row, double* y, const double* inverse, double* norms, int i,
                                int outputs) {
  simd::in_groups_of_four(outputs / W, [&](auto group, int v) {
    substitute_rows<decltype(group)::value, R>(row, y, inverse, norms, i, outputs, v * W);
  });
}

// dot_in_eights of the weights with the offsets z_j - x of W consecutive inputs first.. at
// once (their eights share the weights' loads and are summed by sum_eights), each scaled by
// its a^2: the same bits.
inline V offsets_dots_of_inputs(const double* __restrict weights, const double* __restrict offsets,
                                const double* __restrict inverse_lengthscale, int first, int rows) {
  constexpr int kVectorsPerEight = 8 / W;
  V part[W * kVectorsPerEight];
  for (V& p : part) p = simd::zero();
  for (int p = 0; p < rows; p += 8)
    for (int v = 0; v < kVectorsPerEight; ++v) {
      const V w = simd::load(weights + p + v * W);
      for (int k = 0; k < W; ++k)
        part[k * kVectorsPerEight + v] += w * simd::load(offsets + size_t(first + k) * rows + p + v * W);
    }
  const V a = simd::load(inverse_lengthscale + first);
  return (a * a) * simd::sum_eights(part);
}

}  // namespace

void gp_predict_kernel(const GpView& gp, const double* queries, int n_points, int padded, int pairs,
                       bool include_noise, double* mean, double* variance, int n_var,
                       const GpPredictArrays& s) {
  const int n_out = gp.n_out, m = gp.n_inducing;
  centre_queries(queries, gp.n_in, n_points, padded, pairs, s.centred_queries);
  for (int d = 0; d < n_out; ++d) {
    const double signal_var = gp.signal_var[d];
    kernel_of_output(gp, d, queries, padded, pairs, signal_var, s);
    kernel_times_weights(s.kernel, gp.weights + size_t(d) * m, padded, m, s.row);
    for (int p = 0; p < n_points; ++p) mean[size_t(p) * n_out + d] = gp.output_mean[d] + s.row[p];

    if (!variance || n_var == 0) continue;
    for (int p = 0; p < padded; ++p) s.accumulator[p] = s.accumulator_w[p] = 0;
    solve_lower_rows(gp.chol_kuu + size_t(d) * m * m, m, s.kernel, padded, n_var, s.accumulator,
                     s.inverse_diagonal);  // V
    solve_lower_rows(gp.chol_b + size_t(d) * m * m, m, s.kernel, padded, n_var, s.accumulator_w,
                     s.inverse_diagonal);  // W
    const double noise = include_noise ? gp.noise_var[d] : 0.0;
    for (int p = 0; p < n_var; ++p) {
      const double latent = signal_var - s.accumulator[p] + s.accumulator_w[p];
      variance[size_t(p) * n_out + d] = (latent > 0 ? latent : 0.0) + noise;
    }
  }
}

void gp_predict_shared_kernel(const GpView& gp, const double* queries, int n_points, int padded,
                              int pairs, const double* weights, int n_var, bool include_noise,
                              double* mean, double* expected_variance, const GpPredictArrays& s) {
  const int n_out = gp.n_out, m = gp.n_inducing;
  centre_queries(queries, gp.n_in, n_points, padded, pairs, s.centred_queries);
  kernel_of_output(gp, 0, queries, padded, pairs, 1.0, s);  // the unit kernel c
  for (int d = 0; d < n_out; ++d) {
    kernel_times_weights(s.kernel, gp.shared_scaled_weights + size_t(d) * m, padded, m, s.row);
    for (int p = 0; p < n_points; ++p) mean[size_t(p) * n_out + d] = gp.output_mean[d] + s.row[p];
  }
  if (!expected_variance) return;
  double weight_sum = 0;
  for (int p = 0; p < padded; ++p) {
    s.point_weight[p] = p < n_var ? weights[p] : 0.0;
    weight_sum += s.point_weight[p];
  }
  // v_p = L_0^-1 c(x_p) in place, for the points with a weight; the rest of the rows to
  // a multiple of 8 keep finite kernel values, which their zero weights cancel.
  for (int p = 0; p < padded; ++p) s.accumulator[p] = 0;
  solve_lower_rows(gp.chol_kuu, m, s.kernel, padded, n_var, s.accumulator, s.inverse_diagonal);
  const int rows = padded_points(n_var);
  for (int j = 0; j < m; ++j)
    for (int p = 0; p < rows; ++p)
      s.weighted_kernel[size_t(j) * padded + p] = s.point_weight[p] * s.kernel[size_t(j) * padded + p];
  // G = sum_p w_p v_p v_p^T, lower triangle.
  for (int i = 0; i < m; ++i)
    for (int j = 0; j <= i; ++j)
      s.gram[size_t(i) * m + j] =
          dot_in_eights(s.weighted_kernel + size_t(i) * padded, s.kernel + size_t(j) * padded, rows);
  for (int d = 0; d < n_out; ++d) {
    const double* n_d = gp.shared_variance_form + size_t(d) * m * m;  // symmetric
    double diagonal = 0, off_diagonal = 0;
    for (int i = 0; i < m; ++i) {
      diagonal += n_d[size_t(i) * m + i] * s.gram[size_t(i) * m + i];
      for (int j = 0; j < i; ++j) off_diagonal += n_d[size_t(i) * m + j] * s.gram[size_t(i) * m + j];
    }
    const double latent = gp.signal_var[d] * weight_sum - (diagonal + 2 * off_diagonal);
    expected_variance[d] = (latent > 0 ? latent : 0.0) + (include_noise ? gp.noise_var[d] : 0.0);
  }
}

// Per output at the one query x (gp_predict.hpp: gp_linearise), vectorised across the
// inducing points (GpView::inducing_by_input): the exponents -|D (z_j - x)|^2 / 2 summed
// in ascending coordinate as kernel_of_output sums them centred on x, so the kernel, the
// mean (ascending j) and the variance are gp_predict's bits at that point; the Jacobian
// d mean / dx_i = D_ii^2 sum_j w_j k_j (z_ji - x_i) in eights; the two
// forward substitutions of the kernel column by columns of the factor (every entry still
// subtracts in ascending j, as solve_lower_rows does).
void gp_linearise_kernel(const GpView& gp, const double* x, bool include_noise, double* mean,
                         double* jacobian, int jacobian_stride, double* variance, const GpLineariseArrays& s) {
  const int n_in = gp.n_in, n_out = gp.n_out, m = gp.n_inducing;
  const int padded = padded_points(m), outputs = padded_points(n_out);
  // Zeros in the padding outputs' lanes (they stay finite): each array cleared whole, the
  // outputs' lanes then written below (clearing the few padding lanes row by row is a call
  // of memset per row).
  std::memset(jacobian, 0, sizeof(double) * size_t(n_in) * jacobian_stride);
  std::memset(s.kernel_by_output, 0, sizeof(double) * size_t(m) * outputs);
  std::memset(s.weighted_by_output, 0, sizeof(double) * size_t(m) * outputs);
  for (int d = 0; d < n_out; ++d) {
    const double* inverse_lengthscale = gp.inverse_lengthscale_by_output + size_t(d) * padded_points(n_in);
    const double* by_input = gp.inducing_by_input + size_t(d) * n_in * padded;
    int g = 0;  // 32 inducing points at a time in registers, then eights
    for (; g + 32 <= padded; g += 32)
      squared_distances<32 / W>(by_input + g, padded, x, inverse_lengthscale, n_in, s.kernel + g, s.offsets + g);
    for (; g < padded; g += 8)
      squared_distances<8 / W>(by_input + g, padded, x, inverse_lengthscale, n_in, s.kernel + g, s.offsets + g);
    alignas(64) double table[16];
    for (int j = 0; j < 16; ++j) table[j] = kExp2Sixteenths[j] * gp.signal_var[d];
    for (int v = 0; v < padded; v += W) {
      const V exponent = simd::load(s.kernel + v) * -0.5;
      simd::store(s.kernel + v, scaled_exp_nonpositive(simd::min_zero_nan_zero(exponent), table));
    }
    for (int j = m; j < padded; ++j) s.kernel[j] = 0;

    const double* weights = gp.weights + size_t(d) * m;
    for (int j = 0; j < m; ++j) {
      s.weighted_kernel[j] = s.kernel[j] * weights[j];
      s.weighted_by_output[size_t(j) * outputs + d] = s.weighted_kernel[j];
    }
    for (int j = m; j < padded; ++j) s.weighted_kernel[j] = 0;
    int i = 0;
    for (; i + W <= n_in; i += W) {
      alignas(64) double column[W];
      simd::store(column, offsets_dots_of_inputs(s.weighted_kernel, s.offsets, inverse_lengthscale, i, padded));
      for (int k = 0; k < W; ++k) jacobian[size_t(i + k) * jacobian_stride + d] = column[k];
    }
    for (; i < n_in; ++i) {
      const double a = inverse_lengthscale[i];
      jacobian[size_t(i) * jacobian_stride + d] =
          a * a * dot_in_eights(s.weighted_kernel, s.offsets + size_t(i) * padded, padded);
    }
    if (!variance) continue;
    if (gp.factors_by_output) {  // the substitutions of every output at once, below
      for (int j = 0; j < m; ++j) s.kernel_by_output[size_t(j) * outputs + d] = s.kernel[j];
      continue;
    }

    double norms[2] = {0, 0};  // |V|^2, |W|^2
    for (int f = 0; f < 2; ++f) {
      const double* l = (f == 0 ? gp.chol_kuu : gp.chol_b) + size_t(d) * m * m;
      for (int i = 0; i < m; ++i) s.inverse_diagonal[i] = 1.0 / l[size_t(i) * m + i];
      for (int j = 0; j < m; ++j) {
        const double y = s.kernel[j] * s.inverse_diagonal[j];
        s.kernel[j] = y;
        norms[f] += y * y;
        const double* column = l + size_t(j) * m;
        for (int i = j + 1; i < m; ++i) s.kernel[i] -= column[i] * y;
      }
    }
    const double latent = gp.signal_var[d] - norms[0] + norms[1];
    variance[d] = (latent > 0 ? latent : 0.0) + (include_noise ? gp.noise_var[d] : 0.0);
  }
  // The means: every output's sum in ascending j at once, lane d output d's chain.
  for (int v = 0; v < outputs; v += W) {
    V sum = simd::zero();
    for (int j = 0; j < m; ++j) sum += simd::load(s.weighted_by_output + size_t(j) * outputs + v);
    alignas(64) double lanes[W];
    simd::store(lanes, sum);
    for (int k = 0; k < W && v + k < n_out; ++k) mean[v + k] = gp.output_mean[v + k] + lanes[k];
  }
  if (!variance || !gp.factors_by_output) return;
  // Row by row, a vector of outputs per entry: output d's lane subtracts in ascending j
  // and scales by its reciprocal diagonal exactly as the column-wise loop above does.
  const size_t triangle = size_t(m) * (m + 1) / 2;
  for (int f = 0; f < 2; ++f) {
    const double* l = gp.factors_by_output + f * triangle * outputs;
    const double* inverse = gp.inverse_diagonal_by_output + size_t(f) * m * outputs;
    double* norms = s.norms_by_output + size_t(f) * outputs;
    for (int v = 0; v < outputs; v += W) simd::store(norms + v, simd::zero());
    int i = 0;
    for (; i + 2 <= m; i += 2)
      substitute_rows_all<2>(l + size_t(i) * (i + 1) / 2 * outputs, s.kernel_by_output, inverse + size_t(i) * outputs,
                             norms, i, outputs);
    if (i < m)
      substitute_rows_all<1>(l + size_t(i) * (i + 1) / 2 * outputs, s.kernel_by_output, inverse + size_t(i) * outputs,
                             norms, i, outputs);
  }
  for (int d = 0; d < n_out; ++d) {
    const double latent = gp.signal_var[d] - s.norms_by_output[d] + s.norms_by_output[outputs + d];
    variance[d] = (latent > 0 ? latent : 0.0) + (include_noise ? gp.noise_var[d] : 0.0);
  }
}

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
