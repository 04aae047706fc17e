// guard_fast_kernels.cpp - the guard's fast path per block of points (svm_guard.hpp,
// svm_guard.cpp's classify_fast has its error bound), compiled once per instruction set
// (kernel_table.hpp). Nothing here needs to reproduce libsvm's roundings: the bound
// covers every difference, and uncertain points are recomputed by the exact path.
#include <cstddef>

#include "kernel_path.hpp"
#include "simd.hpp"
#include "svm_guard.hpp"

namespace hgp {
namespace HGP_ISA_NAMESPACE {
namespace {

using simd::V;
using simd::W;
using namespace simd;
constexpr int kBlock = kGuardChunk;  // points per block
constexpr int kVectors = kBlock / W;  // vectors per block row
static_assert(kBlock % 8 == 0, "a block is whole vectors at every width");

// 2^y for -inf <= y <= 0.75 (or NaN, which stays NaN): the fast path's kernel, in base 2
// (the kernel exp(-gamma d2) = 2^y with y = -gamma log2(e) d2 formed directly by the
// distance sums, so no scaling and no Cody-Waite reduction is needed). Proof of its
// error bound, |exp2_fast(y) - 2^y| <= 1.8e-14 2^y + 4.5e-308 (kGuardExpRelError = 1e-13):
//  1. y < -1021 is raised to -1021 (NaN stays NaN: x86 max returns its second operand):
//     then 2^y and the result are both < 4.5e-308, the absolute term. Now -1021 <= y <= 0.75.
//  2. kd = fl(y + (1.5 2^52 + 1023)) lies in [2^52, 2^53), where the doubles are the
//     integers, so n = kd - shifter is exact and is y rounded to an integer, n in
//     [-1021, 1], and f = y - n is exact (Sterbenz: n/2 <= y <= 2n when |y| >= 1/2, else
//     n = 0), |f| <= 1/2.
//  3. p = Horner of sum_k d_k f^k, k <= 11, d_k = fl(ln2^k / k!) (|d_k - ln2^k/k!| <= u
//     ln2^k/k!). With x = f ln2 (real), |x| <= ln2/2 < 0.34658, sum_k ln2^k/k! f^k is the
//     Taylor polynomial T_11(x) of e^x = 2^f:
//       |T_11(x) - e^x| <= |x|^12 / 12! e^|x|                  (Lagrange remainder)
//       |sum (d_k - ln2^k/k!) f^k| <= u e^|x|
//       |Horner rounding| <= gamma_22 sum |d_k| |f|^k <= gamma_22 (1 + u) e^|x|
//     (Higham Thm 5.1: 2 roundings per step without FMA, 1 with), so relative to
//     e^x >= e^-|x|: |p - 2^f| / 2^f <= e^(2|x|) (0.34658^12/12! + u + gamma_22 (1 + u))
//     <= 2 (6.28e-15 + 1.2e-16 + 2.45e-15) < 1.8e-14.
//  4. The result p 2^n, 2^n built in the exponent bits of kd: bits(kd) = bits(1.5 2^52)
//     + 1023 + n, whose low 12 bits are 1023 + n in [2, 1024], so bits(kd) << 52 is
//     exactly 2^n; p 2^n >= 0.7 2^-1021 is a normal double <= 2.9, the product exact.
// tests/lib/test_guard_fast_path.cpp checks it against long double exp2l and std::exp2.
// exp2_fast_each takes it of N vectors in place, each Horner step for all N at once: N
// independent chains of multiply-adds instead of one at a time, the same operations per
// lane (the same bits as exp2_fast of each).
template <int N>
inline void exp2_fast_each(V* y) {
  using namespace simd;
  constexpr double kShifter = 0x1.8p52 + 1023;
  constexpr double kCoefficients[] = {
      0x1.e4cf5158b8ecap-28,  // ln2^10 / 10!
      0x1.b5253d395e7c4p-24, 0x1.62c0223a5c824p-20, 0x1.ffcbfc588b0c7p-17, 0x1.430912f86c787p-13,
      0x1.5d87fe78a6731p-10, 0x1.3b2ab6fba4e77p-7,  0x1.c6b08d704a0c0p-5,  0x1.ebfbdff82c58fp-3,
      0x1.62e42fefa39efp-1,  // ln2
      1.0};
  V kd[N], f[N], p[N];
  for (int n = 0; n < N; ++n) {
    const V clamped = max_keep_nan(set1(-1021.0), y[n]);
    kd[n] = add(clamped, set1(kShifter));
    f[n] = sub(clamped, sub(kd[n], set1(kShifter)));
    p[n] = set1(0x1.e8cac7351bb25p-32);  // ln2^11 / 11!
  }
  for (const double c : kCoefficients)
    for (int n = 0; n < N; ++n) p[n] = fmadd(p[n], f[n], set1(c));
  for (int n = 0; n < N; ++n) y[n] = mul(p[n], shift_bits_left_52(kd[n]));
}

inline V exp2_fast(V y) {
  exp2_fast_each<1>(&y);
  return y;
}

// Vectors of a tile whose exponentials are taken at once (their chains fill the registers).
constexpr int kExpGroup = 8;

// Kernel rows K[sv][point] = 2^y, y = gs_point + gv_sv + sum_i s'_i v_i with the block's
// scaled coordinates s' = 2 c s, gs = -c |s|^2, gv = -c |v|^2, c = gamma log2(e): y is
// -c |s - v|^2 up to rounding (classify_fast's bound). Tiles of SG support vectors x VG
// vectors of points, accumulated over the features (NIN = n_in when small, else 0).
constexpr int kDotVectors = (W == 8 ? 4 : 2) < kVectors ? (W == 8 ? 4 : 2) : kVectors;  // 16 or 8 accumulators
static_assert(kVectors % kDotVectors == 0, "whole tiles");

template <int SG, int NIN>
inline void kernel_tile(const double* sv_rows, const double* sv_scaled_norm, int n_in_runtime, int k,
                        int vg, const double* s_block, const double* s_scaled_norm, double* kernel) {
  using namespace simd;
  constexpr int VG = kDotVectors;
  const int n_in = NIN > 0 ? NIN : n_in_runtime;
  V acc[SG][VG];
  for (int j = 0; j < SG; ++j) {
    const V gv = set1(sv_scaled_norm[k + j]);
    for (int v = 0; v < VG; ++v) acc[j][v] = add(load(s_scaled_norm + (vg + v) * W), gv);
  }
  const double* sv = sv_rows + size_t(k) * n_in;
  for (int i = 0; i < n_in; ++i) {
    V s[VG];
    for (int v = 0; v < VG; ++v) s[v] = load(s_block + size_t(i) * kBlock + (vg + v) * W);
    for (int j = 0; j < SG; ++j) {
      const V b = set1(sv[size_t(j) * n_in + i]);
      for (int v = 0; v < VG; ++v) acc[j][v] = fmadd(s[v], b, acc[j][v]);
    }
  }
  constexpr int kVectors = SG * VG, kGroup = kVectors < kExpGroup ? kVectors : kExpGroup;
  static_assert(kVectors % kGroup == 0, "whole groups");
  for (int e = 0; e < kVectors; e += kGroup) exp2_fast_each<kGroup>(&acc[0][0] + e);
  for (int j = 0; j < SG; ++j) {
    double* row = kernel + size_t(k + j) * kBlock;
    for (int v = 0; v < VG; ++v) store(row + (vg + v) * W, acc[j][v]);
  }
}

template <int NIN>
void kernel_rows(const double* sv_rows, const double* sv_scaled_norm, int n_sv, int n_in,
                 const double* s_block, const double* s_scaled_norm, int vectors, double* kernel) {
  for (int vg = 0; vg < vectors; vg += kDotVectors) {
    int k = 0;
    for (; k + 4 <= n_sv; k += 4)
      kernel_tile<4, NIN>(sv_rows, sv_scaled_norm, n_in, k, vg, s_block, s_scaled_norm, kernel);
    for (; k < n_sv; ++k)
      kernel_tile<1, NIN>(sv_rows, sv_scaled_norm, n_in, k, vg, s_block, s_scaled_norm, kernel);
  }
}

// partial[(c (n_class - 1) + j) kBlock + point] = sum over the SVs k of class c, in
// ascending order, of sv_coef[j][k] K[k][point]: ROWS coefficient rows j.. at a time
// (sharing the kernel loads), VG vectors of points at a time.
template <int ROWS, int VG>
inline void partial_tile(const double* coef0, int n_sv, int n_c, const double* kernel_rows, int vg,
                         double* out0) {
  using namespace simd;
  V acc[ROWS][VG];
  for (int r = 0; r < ROWS; ++r)
    for (int v = 0; v < VG; ++v) acc[r][v] = set1(0.0);
  for (int k = 0; k < n_c; ++k) {
    const double* kr = kernel_rows + size_t(k) * kBlock + vg * W;
    V kv[VG];
    for (int v = 0; v < VG; ++v) kv[v] = load(kr + v * W);
    for (int r = 0; r < ROWS; ++r) {
      const V c = set1(coef0[size_t(r) * n_sv + k]);
      for (int v = 0; v < VG; ++v) acc[r][v] = fmadd(c, kv[v], acc[r][v]);
    }
  }
  for (int r = 0; r < ROWS; ++r)
    for (int v = 0; v < VG; ++v) store(out0 + size_t(r) * kBlock + (vg + v) * W, acc[r][v]);
}

constexpr int kPartialVectors = kVectors < 4 ? kVectors : 4;  // vectors of points per partial_tile
static_assert(kVectors % kPartialVectors == 0, "whole tiles");

template <int ROWS>
inline void partial_rows(const double* coef0, int n_sv, int n_c, const double* kernel_rows, int vectors,
                         double* out0) {
  constexpr int VG = kPartialVectors;
  int vg = 0;
  for (; vg + VG <= vectors; vg += VG) partial_tile<ROWS, VG>(coef0, n_sv, n_c, kernel_rows, vg, out0);
  for (; vg < vectors; vg += kDotVectors)  // a short block's last kernel tile
    partial_tile<ROWS, kDotVectors>(coef0, n_sv, n_c, kernel_rows, vg, out0);
}

void class_partials(const SvmView& svm, const double* kernel, int vectors, double* partial) {
  // Rows per tile: up to 6 with 32 vector registers (24 accumulators), else 2. A block of
  // one kernel tile of points (8 guard samples, say) takes up to 6 on every path:
  // partial_rows then runs one tile of kDotVectors (12 accumulators), and with 2 rows its
  // few chains over the SVs would wait on each other.
  constexpr int kMaxRows = W == 8 ? 6 : 2;
  const int max_rows = vectors <= kDotVectors ? 6 : kMaxRows;
  const int n_coef = svm.n_class - 1, n_sv = svm.n_sv;
  for (int c = 0; c < svm.n_class; ++c) {
    const int start = svm.sv_start[c], n_c = svm.n_sv_per_class[c];
    const double* rows = kernel + size_t(start) * kBlock;
    double* out = partial + size_t(c) * n_coef * kBlock;
    for (int j = 0; j < n_coef;) {
      const int left = n_coef - j;
      const int take = left < max_rows ? left : max_rows;
      const double* coef = svm.sv_coef + size_t(j) * n_sv + start;
      double* o = out + size_t(j) * kBlock;
      switch (take) {
        case 6: partial_rows<6>(coef, n_sv, n_c, rows, vectors, o); break;
        case 5: partial_rows<5>(coef, n_sv, n_c, rows, vectors, o); break;
        case 4: partial_rows<4>(coef, n_sv, n_c, rows, vectors, o); break;
        case 3: partial_rows<3>(coef, n_sv, n_c, rows, vectors, o); break;
        case 2: partial_rows<2>(coef, n_sv, n_c, rows, vectors, o); break;
        default: partial_rows<1>(coef, n_sv, n_c, rows, vectors, o); break;
      }
      j += take;
    }
  }
}

// Votes, certainty and the winning class of a block, W points at a time: dec = the two
// classes' partial sums - rho; certain where |dec| > alpha + beta e (the bound of
// classify_fast) for every pair and the point is ok; dec > 0 votes a, else b (libsvm);
// the first class with most votes wins. NC = n_class (votes in registers), 0: any.
template <int NC>
void vote_block(const SvmView& svm, const double* partial, const double* alpha, const double* beta,
                const double* point_ok, const double* kernel_error, int vectors, double* votes_memory,
                double* best_class, double* certain) {
  using namespace simd;
  const int n_class = NC > 0 ? NC : svm.n_class;
  const int n_coef = n_class - 1;
  const V one = set1(1.0), zero = set1(0.0);
  for (int v = 0; v < vectors; ++v) {
    V local[NC > 0 ? NC : 1];
    V* votes = NC > 0 ? local : reinterpret_cast<V*>(votes_memory);
    for (int c = 0; c < n_class; ++c) votes[c] = zero;
    V sure = load(point_ok + v * W);
    const V error = load(kernel_error + v * W);
    int q = 0;
    for (int a = 0; a < n_class; ++a)
      for (int b = a + 1; b < n_class; ++b, ++q) {
        const V sum = add(load(partial + (size_t(a) * n_coef + (b - 1)) * kBlock + v * W),
                          load(partial + (size_t(b) * n_coef + a) * kBlock + v * W));
        const V dec = sub(sum, set1(svm.rho[q]));
        const V bound = fmadd(set1(beta[q]), error, set1(alpha[q]));
        sure = mul(sure, one_if_gt(abs(dec), bound));  // 0 also for NaN
        const V pos = one_if_gt(dec, zero);             // dec > 0 votes a, else b
        votes[a] = add(votes[a], pos);
        votes[b] = add(votes[b], sub(one, pos));
      }
    V best = zero, best_votes = votes[0];
    for (int c = 1; c < n_class; ++c) {  // the first class with most votes
      best = select_gt(votes[c], best_votes, set1(double(c)), best);
      best_votes = select_gt(votes[c], best_votes, votes[c], best_votes);
    }
    store(best_class + v * W, best);
    store(certain + v * W, sure);
  }
}

}  // namespace

void guard_fast_block(const SvmView& svm, const GuardFastBlock& b, const double* x, int count) {
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class;
  const double *sv_rows = b.sv_rows, *sv_scaled_norm = b.sv_scaled_norm, *alpha = b.alpha, *beta = b.beta;
  const double sv_max = b.sv_max, norm_factor = b.norm_factor, x_scale = b.x_scale;
  const double error_margin = b.error_margin, error_const = b.error_const, c = b.c;
  double *s_block = b.s_block, *s_scaled_norm = b.s_scaled_norm, *kernel_error = b.kernel_error;
  double *point_ok = b.point_ok, *best_class = b.best_class, *certain = b.certain;
  double *kernel = b.kernel, *partial = b.partial, *votes = b.votes;
  // Only the kernel tiles that hold the count points are computed (kDotVectors vectors:
  // 8 points with AVX2): a short block (a rollout's few samples per component) costs what
  // its points cost.
  static_assert(kPartialVectors % kDotVectors == 0, "a partial tile is whole kernel tiles");
  const int vectors = ((count + W * kDotVectors - 1) / (W * kDotVectors)) * kDotVectors;
  const int lanes = vectors * W;
  // Gather the block as [feature][point] (lanes beyond count repeat the last point),
  // then standardise exactly as the exact path does (same expression, same doubles).
  for (int p = 0; p < lanes; ++p) {
    const double* xp = x + size_t(p < count ? p : count - 1) * n_in;
    for (int i = 0; i < n_in; ++i) s_block[size_t(i) * kBlock + p] = xp[i];
  }
  for (int i = 0; i < n_in; ++i) {
    const V mean = set1(svm.input_mean[i]), sd = set1(svm.input_std[i]);
    double* row = s_block + size_t(i) * kBlock;
    for (int v = 0; v < vectors; ++v) store(row + v * W, div(sub(load(row + v * W), mean), sd));
  }
  // Per point: |s|^2, the finiteness test and the kernel error bound; then the scaled
  // coordinates s' = 2 c s (in place) and gs = -c |s|^2 for kernel_rows.
  for (int v = 0; v < vectors; ++v) {
    V sn = set1(0.0), sa = set1(0.0);
    for (int i = 0; i < n_in; ++i) {
      const V s = load(s_block + size_t(i) * kBlock + v * W);
      sn = fmadd(s, s, sn);
      sa = add(sa, abs(s));
    }
    V ok = one_if_gt(set1(1e100), sa);  // 0 for NaN, inf, huge
    const V r = fmadd(sqrt(sn), set1(norm_factor), set1(sv_max));
    const V xv = mul(mul(r, r), set1(x_scale));
    ok = mul(ok, one_if_gt(set1(0.5), xv));
    store(kernel_error + v * W, fmadd(xv, set1(4 * error_margin), set1(error_const)));
    store(point_ok + v * W, ok);
    store(s_scaled_norm + v * W, mul(sn, set1(-c)));
    for (int i = 0; i < n_in; ++i) {
      double* si = s_block + size_t(i) * kBlock + v * W;
      store(si, mul(load(si), set1(2 * c)));
    }
  }
  switch (n_in) {  // the feature loop unrolled for the small guards
    case 1: kernel_rows<1>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, vectors, kernel); break;
    case 2: kernel_rows<2>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, vectors, kernel); break;
    case 3: kernel_rows<3>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, vectors, kernel); break;
    case 4: kernel_rows<4>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, vectors, kernel); break;
    default: kernel_rows<0>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, vectors, kernel);
  }
  class_partials(svm, kernel, vectors, partial);
  switch (n_class) {  // votes in registers for the usual class counts
    case 2: vote_block<2>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 3: vote_block<3>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 4: vote_block<4>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 5: vote_block<5>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 6: vote_block<6>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 7: vote_block<7>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    case 8: vote_block<8>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain); break;
    default: vote_block<0>(svm, partial, alpha, beta, point_ok, kernel_error, vectors, votes, best_class, certain);
  }
}

void guard_exp2(const double* arguments, double* values, int n) {
  alignas(64) double in[W], out[W];
  for (int first = 0; first < n; first += W) {
    const int count = n - first < W ? n - first : W;
    for (int j = 0; j < W; ++j) in[j] = arguments[first + (j < count ? j : count - 1)];
    store(out, exp2_fast(load(in)));
    for (int j = 0; j < count; ++j) values[first + j] = out[j];
  }
}

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
