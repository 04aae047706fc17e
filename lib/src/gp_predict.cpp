// gp_predict.cpp - batched sparse GP prediction on Eigen maps over scratch memory.
#include "gp_predict.hpp"

#include <Eigen/Core>

namespace hgp {

namespace {
using MatrixMap = Eigen::Map<Eigen::MatrixXd, Eigen::Aligned64>;
using ConstMatrixMap = Eigen::Map<const Eigen::MatrixXd>;
using VectorMap = Eigen::Map<Eigen::VectorXd, Eigen::Aligned64>;

constexpr int kPadLanes = 8;  // kernel rows are padded to whole vectors of 8 (kLanes)
inline int padded_points(int n_points) { return (n_points + kPadLanes - 1) / kPadLanes * kPadLanes; }
}  // namespace

size_t gp_predict_scratch_bytes(int n_in, int m, int max_points) {
  const size_t p = size_t(padded_points(max_points));
  return aligned_bytes<double>(size_t(n_in) * p)     // centred queries (P x n_in)
         + aligned_bytes<double>(size_t(n_in) * m)   // D^2 (z - c)
         + aligned_bytes<double>(n_in)               // 1 / lengthscale
         + aligned_bytes<double>(p)                  // -|q|^2 / 2
         + aligned_bytes<double>(m)                  // -|z|^2 / 2
         + aligned_bytes<double>(size_t(m) * p)      // kernel, then the solves in place
         + aligned_bytes<double>(m)                  // 1 / diagonal of L_uu, then of L_B
         + aligned_bytes<double>(p) * 3;             // mean row, |V|^2 and |W|^2 accumulators
}

namespace {

// Doubles operated on lane by lane in one native vector register (8 with AVX-512, 4 with
// AVX, 2 with the SSE2 baseline: a wider generic vector than the target has is lowered
// badly by GCC). Each lane performs exactly the scalar IEEE operations (no FMA:
// -ffp-contract=off), so the width changes no result.
#if defined(__AVX512F__)
constexpr int kLanes = 8;
constexpr int kAccumulators = 16;  // of 32 vector registers
#elif defined(__AVX__)
constexpr int kLanes = 4;
constexpr int kAccumulators = 8;  // of 16
#else
constexpr int kLanes = 2;
constexpr int kAccumulators = 8;  // of 16
#endif
typedef double LanesV __attribute__((vector_size(8 * kLanes), may_alias));
typedef long long LanesI __attribute__((vector_size(8 * kLanes), may_alias));
typedef unsigned long long LanesU __attribute__((vector_size(8 * kLanes), may_alias));
static_assert(kPadLanes % kLanes == 0, "kernel columns must be whole vectors");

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
// <= 2.2 ulp with a scale (Eigen's exp alone is 2 ulp from glibc's; the code it replaces
// then multiplied by the scale); exactly scale at 0. Only IEEE multiplies and adds (no
// FMA, -ffp-contract=off), so every build computes the same bits; ~1.5x the speed of
// Eigen's exp with AVX-512. (Below -708 the intermediate values are garbage that the
// final select discards; none is subnormal.)
inline LanesV scaled_exp_nonpositive(LanesV x, const double* __restrict table) {
  constexpr double kMin = -708.0, kSixteenLog2e = 16 * 1.4426950408889634074;
  constexpr double kLn2HiBy16 = 6.93147180369123816490e-01 / 16;  // 32 significant bits
  constexpr double kLn2LoBy16 = 1.90821492927058770002e-10 / 16;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52
  const LanesV k = x * kSixteenLog2e + kRound;
  const LanesV n = k - kRound;                             // 16 a + j, |n| <= 16340
  const LanesV r = (x - n * kLn2HiBy16) - n * kLn2LoBy16;  // n kLn2HiBy16 is exact
  LanesV p = r * (1.0 / 5040.0) + (1.0 / 720.0);
  p = p * r + (1.0 / 120.0);
  p = p * r + (1.0 / 24.0);
  p = p * r + (1.0 / 6.0);
  p = p * r + 0.5;
  p = p * r + 1.0;
  const LanesV expm1_r = p * r;
  const LanesI bits = (LanesI)k;  // low bits: n in two's complement
  const LanesI j = bits & 15;
#if defined(__AVX512F__)
  const LanesV t = __builtin_shuffle(*reinterpret_cast<const LanesV*>(table),
                                     *reinterpret_cast<const LanesV*>(table + 8), j);
#else
  LanesV t;
  for (int lane = 0; lane < kLanes; ++lane) t[lane] = table[j[lane]];
#endif
  // 2^a from the exponent field: a = n >> 4 (the shift's top bits fall off in << 52).
  const LanesI two_to_a = (LanesI)((((LanesU)bits >> 4) + 1023) << 52);
  return x < kMin ? LanesV{} : (t * expm1_r + t) * (LanesV)two_to_a;
}

// Rows i0 .. i0 + R - 1 of the forward substitution for G vectors of points (x: the
// first point's row 0, rows `stride` apart): R x G independent accumulators, so the
// subtraction chains (one per row and vector) overlap and each loaded vector of
// earlier rows serves R rows. Every row sums in ascending j exactly as the textbook
// substitution, so the blocking changes no result.
template <int G, int R>
inline void solve_rows(const double* __restrict l, const double* __restrict inverse_diagonal, int m,
                       int i0, double* __restrict x, int stride, LanesV* __restrict nv) {
  LanesV acc[R][G];
  #pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    const LanesV* xi = reinterpret_cast<const LanesV*>(x + size_t(i0 + r) * stride);
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) acc[r][g] = xi[g];
  }
  for (int j = 0; j < i0; ++j) {
    const LanesV* xj = reinterpret_cast<const LanesV*>(x + size_t(j) * stride);
    const double* lj = l + size_t(j) * m + i0;  // L(i0 .. i0 + R - 1, j)
    LanesV y[G];
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) y[g] = xj[g];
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
    LanesV* xi = reinterpret_cast<LanesV*>(x + size_t(i0 + r) * stride);
    #pragma GCC unroll 16
    for (int g = 0; g < G; ++g) {
      acc[r][g] *= inverse;
      xi[g] = acc[r][g];
      nv[g] += acc[r][g] * acc[r][g];
    }
  }
}

// G vectors of rows of X starting at x: see solve_lower_rows.
template <int G>
void solve_lower_group(const double* l, const double* inverse_diagonal, int m, double* x, int stride,
                       double* norm) {
  constexpr int R = kAccumulators / G > 1 ? kAccumulators / G : 1;
  LanesV* nv = reinterpret_cast<LanesV*>(norm);
  int i0 = 0;
  for (; i0 + R <= m; i0 += R) solve_rows<G, R>(l, inverse_diagonal, m, i0, x, stride, nv);
  for (; i0 < m; ++i0) solve_rows<G, 1>(l, inverse_diagonal, m, i0, x, stride, nv);
}

// X <- X L^-T in place for the first `rows` rows of X (P x m, column-major, P =
// padded_points(p) rows, 64-byte aligned columns) and L (m x m lower, column-major): for
// every row x of X (one query point) the forward substitution L y = x with sums in
// ascending j, vectorised across the points and blocked over the rows of L (see
// solve_rows); the division by L(i, i) is a multiplication by its reciprocal (scratch:
// m doubles), which keeps the division's latency out of the dependency chain from row to
// row and its throughput (a fraction of the multiplier's) out of the loop. Adds |y|^2
// of every row to norm (P, aligned).
void solve_lower_rows(const double* l, int m, double* x, int padded, int rows, double* norm,
                      double* inverse_diagonal) {
  if (rows <= 0) return;
  for (int i = 0; i < m; ++i) inverse_diagonal[i] = l[size_t(i) * m + i];
  for (int i = 0; i < m; ++i) inverse_diagonal[i] = 1.0 / inverse_diagonal[i];
  constexpr int kGroup = 4;
  int b = 0;
  const int blocks = (rows + kLanes - 1) / kLanes;
  const double* r = inverse_diagonal;
  for (; b + kGroup <= blocks; b += kGroup)
    solve_lower_group<kGroup>(l, r, m, x + b * kLanes, padded, norm + b * kLanes);
  for (; b + 2 <= blocks; b += 2) solve_lower_group<2>(l, r, m, x + b * kLanes, padded, norm + b * kLanes);
  for (; b < blocks; ++b) solve_lower_group<1>(l, r, m, x + b * kLanes, padded, norm + b * kLanes);
}

}  // namespace

bool gp_predict(const GpView& gp, const double* queries, int n_points, bool include_noise,
                double* mean, double* variance, ScratchArena& scratch, int n_variance_points) {
  const int n_var = n_variance_points < 0 || n_variance_points > n_points ? n_points : n_variance_points;
  const int n_in = gp.n_in, n_out = gp.n_out, m = gp.n_inducing;
  const int padded = padded_points(n_points);  // rows of the kernel (padding: the centre)
  ScratchScope scope(scratch);
  double* centred_queries = scratch.push<double>(size_t(n_in) * padded);
  double* weighted_inducing = scratch.push<double>(size_t(n_in) * m);
  double* inverse_lengthscale = scratch.push<double>(n_in);
  double* query_half_norm = scratch.push<double>(padded);
  double* inducing_half_norm = scratch.push<double>(m);
  double* kernel = scratch.push<double>(size_t(m) * padded);
  double* inverse_diagonal = scratch.push<double>(m);
  double* row = scratch.push<double>(padded);
  double* accumulator = scratch.push<double>(padded);
  double* accumulator_w = scratch.push<double>(padded);
  if (!centred_queries || !weighted_inducing || !inverse_lengthscale || !query_half_norm ||
      !inducing_half_norm || !kernel || !inverse_diagonal || !row || !accumulator || !accumulator_w)
    return false;

  // Distances are translation invariant: everything is centred on the first query point.
  // The queries stay unscaled (points x n_in, shared by all outputs); the padding rows
  // are the centre itself (zero), so they stay finite in the solves.
  const double* centre = queries;
  for (int i = 0; i < n_in; ++i) {
    double* column = centred_queries + size_t(i) * padded;
    for (int p = 0; p < n_points; ++p) column[p] = queries[size_t(p) * n_in + i] - centre[i];
    for (int p = n_points; p < padded; ++p) column[p] = 0;
  }
  const MatrixMap q(centred_queries, padded, n_in);
  MatrixMap z(weighted_inducing, n_in, m);
  MatrixMap kt(kernel, padded, m);  // kernel transposed: one column per inducing point
  VectorMap z_half_norm(inducing_half_norm, m);
  VectorMap mean_row(row, padded);

  for (int d = 0; d < n_out; ++d) {
    const double* lengthscale = gp.lengthscale + size_t(d) * n_in;
    const double* inducing = gp.inducing + size_t(d) * n_in * m;
    const double signal_var = gp.signal_var[d];
    for (int i = 0; i < n_in; ++i) inverse_lengthscale[i] = 1.0 / lengthscale[i];
    // -|D (q - c)|^2 / 2, D = diag(1 / lengthscale).
    for (int p = 0; p < padded; ++p) query_half_norm[p] = 0;
    for (int i = 0; i < n_in; ++i) {
      const double a = inverse_lengthscale[i];
      const double* column = centred_queries + size_t(i) * padded;
      for (int p = 0; p < padded; ++p) {
        const double t = column[p] * a;
        query_half_norm[p] += t * t;
      }
    }
    for (int p = 0; p < padded; ++p) query_half_norm[p] *= -0.5;
    // D (z - c), its squared norms -> -|D (z - c)|^2 / 2, then D^2 (z - c).
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < n_in; ++i)
        weighted_inducing[size_t(j) * n_in + i] =
            (inducing[size_t(j) * n_in + i] - centre[i]) * inverse_lengthscale[i];
    z_half_norm.noalias() = z.colwise().squaredNorm().transpose() * -0.5;
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < n_in; ++i) weighted_inducing[size_t(j) * n_in + i] *= inverse_lengthscale[i];

    // -d2 / 2 = (-|q|^2/2 - |z|^2/2) + q^T D^2 z (exactly -0.5 (|q|^2 + |z|^2 - 2 q.z)):
    // the norms first, then the GEMM adds the inner products (which also saves Eigen's
    // zeroing of its destination).
    for (int j = 0; j < m; ++j) {
      double* column = kernel + size_t(j) * padded;
      const double hz = inducing_half_norm[j];
      for (int p = 0; p < padded; ++p) column[p] = query_half_norm[p] + hz;
    }
    kt.noalias() += q * z;  // (P x n_in) (n_in x m)

    // k = signal_var exp(min(-d2 / 2, 0)) (a NaN distance counts as 0).
    alignas(64) double table[16];
    for (int j = 0; j < 16; ++j) table[j] = kExp2Sixteenths[j] * signal_var;
    LanesV* kv = reinterpret_cast<LanesV*>(kernel);
    for (size_t v = 0; v < size_t(padded) * m / kLanes; ++v) {
      const LanesV s = kv[v];
      kv[v] = scaled_exp_nonpositive(s < 0 ? s : LanesV{}, table);
    }

    mean_row.noalias() = kt * ConstMatrixMap(gp.weights + size_t(d) * m, m, 1);
    for (int p = 0; p < n_points; ++p) mean[size_t(p) * n_out + d] = gp.output_mean[d] + row[p];

    if (!variance || n_var == 0) continue;
    for (int p = 0; p < padded; ++p) accumulator[p] = accumulator_w[p] = 0;
    solve_lower_rows(gp.chol_kuu + size_t(d) * m * m, m, kernel, padded, n_var, accumulator,
                     inverse_diagonal);  // V
    solve_lower_rows(gp.chol_b + size_t(d) * m * m, m, kernel, padded, n_var, accumulator_w,
                     inverse_diagonal);  // W
    const double noise = include_noise ? gp.noise_var[d] : 0.0;
    for (int p = 0; p < n_var; ++p) {
      const double latent = signal_var - accumulator[p] + accumulator_w[p];
      variance[size_t(p) * n_out + d] = (latent > 0 ? latent : 0.0) + noise;
    }
  }
  return true;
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

}  // namespace hgp
