// svm_guard.cpp - libsvm's RBF one-vs-one decision function on flat arrays.
#include "svm_guard.hpp"

#if defined(__SSE2__)
#include <immintrin.h>
#endif
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_pd() as the unused merge source and
// then warn about it at every call site (GCC PR 105593); nothing here is uninitialised.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <cfloat>
#include <cmath>
#include <cstring>

namespace hgp {

namespace {
thread_local GuardFastCounts t_fast_counts;

size_t exact_scratch_bytes(const SvmView& svm) {
  const size_t lanes = kGuardBlock;
  return aligned_bytes<double>(size_t(svm.n_in) * lanes)            // standardised block
         + aligned_bytes<double>(size_t(svm.n_sv) * lanes)          // kernel values [sv][lane]
         + aligned_bytes<double>(size_t(svm_pair_count(svm)) * lanes)  // decision values
         + aligned_bytes<int32_t>(size_t(svm.n_class) * lanes);     // votes
}

size_t fast_scratch_bytes(const SvmView& svm) {
  const size_t c = kGuardChunk, n_sv = size_t(svm.n_sv), n_in = size_t(svm.n_in);
  const size_t n_class = size_t(svm.n_class > 1 ? svm.n_class : 1);
  const size_t n_pairs = size_t(svm_pair_count(svm));
  return aligned_bytes<double>(n_sv)                        // -c |v|^2 per SV
         + 2 * aligned_bytes<double>(n_pairs)               // bound coefficients per pair
         + aligned_bytes<double>(n_in * c)                  // scaled block [feature][point]
         + 5 * aligned_bytes<double>(c)                     // -c |s|^2, kernel error, ok, best, certain
         + aligned_bytes<double>(n_sv * c)                  // kernel [sv][point]
         + aligned_bytes<double>(n_class * (n_class - 1) * c)  // per-class partial sums
         + aligned_bytes<double>(n_class * 8);              // votes (one vector per class)
}
}  // namespace

GuardFastCounts guard_fast_counts() { return t_fast_counts; }
void reset_guard_fast_counts() { t_fast_counts = GuardFastCounts{}; }

size_t svm_scratch_bytes(const SvmView& svm) {
  return exact_scratch_bytes(svm) + fast_scratch_bytes(svm);
}

void transpose_support_vectors(const SvmView& svm, double* rows) {
  for (int s = 0; s < svm.n_sv; ++s)
    for (int i = 0; i < svm.n_in; ++i)
      rows[size_t(s) * svm.n_in + i] = svm.support_vectors[size_t(i) * svm.n_sv + s];
}

double svm_flops_per_point(const SvmView& svm) {
  // distances: sub, mul, add per feature and SV; scale + exp per SV; decision sums.
  double decision = 0;
  for (int a = 0; a < svm.n_class; ++a)
    for (int b = a + 1; b < svm.n_class; ++b)
      decision += 2.0 * (svm.n_sv_per_class[a] + svm.n_sv_per_class[b]) + 1;
  return 3.0 * svm.n_sv * svm.n_in + 2.0 * svm.n_sv + decision + 2.0 * svm.n_in;
}

double svm_fast_flops_per_point(const SvmView& svm) {
  // standardise, |s|^2 and scaling; per SV: the exponent (n_in multiply-adds + 1), 2^y
  // (1); per-class decision sums ((n_class - 1) multiply-adds per SV); pair sums.
  return 6.0 * svm.n_in + (2.0 * svm.n_in + 2) * svm.n_sv + 2.0 * (svm.n_class - 1) * svm.n_sv +
         2.0 * svm_pair_count(svm);
}

namespace {

// Two doubles operated on lane by lane (one SSE2 register, the baseline of x86-64).
// Each lane performs exactly the scalar IEEE operations (no FMA: -ffp-contract=off),
// so vectorising across points changes no result.
typedef double Lanes2 __attribute__((vector_size(16), aligned(16), may_alias));

// One block of 2 * G lanes (G groups of two points); lanes beyond `count` repeat the
// last point and are computed but not reported.
template <int G>
void classify_block(const SvmView& svm, const double* sv_rows, const double* inputs, int count,
                    int32_t* labels, double* decision_values, double* standardised, double* kernel,
                    double* decision, int32_t* votes) {
  constexpr int L = 2 * G;
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class;
  for (int b = 0; b < L; ++b) {
    const double* x = inputs + size_t(b < count ? b : count - 1) * n_in;
    for (int i = 0; i < n_in; ++i)
      standardised[i * L + b] = (x[i] - svm.input_mean[i]) / svm.input_std[i];
  }
  // Squared distances, feature by feature in ascending index for every (sv, lane).
  const double minus_gamma = -svm.gamma;
  for (int s = 0; s < n_sv; ++s) {
    const double* sv = sv_rows + size_t(s) * n_in;
    Lanes2 sum[G];
    for (int g = 0; g < G; ++g) sum[g] = Lanes2{0, 0};
    for (int i = 0; i < n_in; ++i) {
      const double v = sv[i];  // broadcast by the vector-scalar operators
      const Lanes2* xs = reinterpret_cast<const Lanes2*>(standardised + i * L);
      for (int g = 0; g < G; ++g) {
        const Lanes2 d = xs[g] - v;
        sum[g] += d * d;
      }
    }
    double* k = kernel + size_t(s) * L;
    for (int g = 0; g < G; ++g)
      for (int b = 0; b < 2; ++b) k[2 * g + b] = std::exp(minus_gamma * sum[g][b]);
  }
  // One-vs-one decision values in libsvm's pair order, each sum in ascending SV order.
  for (int c = 0; c < n_class * L; ++c) votes[c] = 0;
  int p = 0;
  for (int a = 0; a < n_class; ++a) {
    for (int bc = a + 1; bc < n_class; ++bc, ++p) {
      const int start_a = svm.sv_start[a], start_b = svm.sv_start[bc];
      const int count_a = svm.n_sv_per_class[a], count_b = svm.n_sv_per_class[bc];
      const double* coef_a = svm.sv_coef + size_t(bc - 1) * n_sv;  // sv_coef[b-1]
      const double* coef_b = svm.sv_coef + size_t(a) * n_sv;       // sv_coef[a]
      Lanes2 sum[G];
      for (int g = 0; g < G; ++g) sum[g] = Lanes2{0, 0};
      for (int k = 0; k < count_a; ++k) {
        const double c = coef_a[start_a + k];
        const Lanes2* kv = reinterpret_cast<const Lanes2*>(kernel + size_t(start_a + k) * L);
        for (int g = 0; g < G; ++g) sum[g] += c * kv[g];
      }
      for (int k = 0; k < count_b; ++k) {
        const double c = coef_b[start_b + k];
        const Lanes2* kv = reinterpret_cast<const Lanes2*>(kernel + size_t(start_b + k) * L);
        for (int g = 0; g < G; ++g) sum[g] += c * kv[g];
      }
      const double rho = svm.rho[p];
      for (int g = 0; g < G; ++g)
        for (int b = 0; b < 2; ++b) {
          const double dec = sum[g][b] - rho;
          decision[p * L + 2 * g + b] = dec;
          if (dec > 0)
            ++votes[a * L + 2 * g + b];
          else
            ++votes[bc * L + 2 * g + b];
        }
    }
  }
  const int n_pairs = p;
  for (int b = 0; b < count; ++b) {
    int best = 0;
    for (int c = 1; c < n_class; ++c)
      if (votes[c * L + b] > votes[best * L + b]) best = c;
    labels[b] = svm.labels[best];
    if (decision_values)
      for (int q = 0; q < n_pairs; ++q) decision_values[size_t(b) * n_pairs + q] = decision[q * L + b];
  }
}

}  // namespace

bool svm_classify_exact(const SvmView& svm, const double* support_vector_rows,
                        const double* inputs, int n_points, int32_t* labels,
                        double* decision_values, ScratchArena& scratch) {
  if (svm.n_class <= 1 || svm.n_sv == 0) {
    for (int i = 0; i < n_points; ++i) labels[i] = svm.n_class >= 1 ? svm.labels[0] : 0;
    return true;
  }
  ScratchScope scope(scratch);
  double* standardised = scratch.push<double>(size_t(svm.n_in) * kGuardBlock);
  double* kernel = scratch.push<double>(size_t(svm.n_sv) * kGuardBlock);
  double* decision = scratch.push<double>(size_t(svm_pair_count(svm)) * kGuardBlock);
  int32_t* votes = scratch.push<int32_t>(size_t(svm.n_class) * kGuardBlock);
  if (!votes) return false;
  const int n_pairs = svm_pair_count(svm);
  for (int first = 0; first < n_points; first += kGuardBlock) {
    const int count = n_points - first < kGuardBlock ? n_points - first : kGuardBlock;
    const double* block = inputs + size_t(first) * svm.n_in;
    double* values = decision_values ? decision_values + size_t(first) * n_pairs : nullptr;
    if (count <= 2)  // a single point (hgp_guard_predict) or a short tail
      classify_block<1>(svm, support_vector_rows, block, count, labels + first, values,
                        standardised, kernel, decision, votes);
    else
      classify_block<kGuardBlock / 2>(svm, support_vector_rows, block, count, labels + first,
                                      values, standardised, kernel, decision, votes);
  }
  return true;
}

namespace {

// ---------------------------------------------------------------------------------
// The fast path (labels only). Everything below is vectorised across the points of a
// block of kGuardChunk points, with the widest vectors the build has (AVX-512: 8
// doubles, AVX2: 4, SSE2: 2). Nothing here needs to reproduce libsvm's roundings: the
// bound of classify_fast covers every difference, and uncertain points are recomputed
// by the exact path.
// ---------------------------------------------------------------------------------
namespace simd {
#if defined(__AVX512F__)
constexpr int W = 8;
typedef __m512d V;
inline V load(const double* p) { return _mm512_load_pd(p); }
inline void store(double* p, V v) { _mm512_store_pd(p, v); }
inline V set1(double x) { return _mm512_set1_pd(x); }
inline V add(V a, V b) { return _mm512_add_pd(a, b); }
inline V sub(V a, V b) { return _mm512_sub_pd(a, b); }
inline V mul(V a, V b) { return _mm512_mul_pd(a, b); }
inline V div(V a, V b) { return _mm512_div_pd(a, b); }
inline V sqrt(V a) { return _mm512_sqrt_pd(a); }
inline V fmadd(V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); }  // a b + c
// max(lo, a) by x86 rules: a when either is NaN, so a NaN argument stays NaN.
inline V max_keep_nan(V lo, V a) { return _mm512_max_pd(lo, a); }
inline V abs(V a) { return _mm512_abs_pd(a); }
// 1.0 where a > b (false for NaN), else 0.0.
inline V one_if_gt(V a, V b) {
  return _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(a, b, _CMP_GT_OQ), set1(1.0));
}
// x where a > b, else y.
inline V select_gt(V a, V b, V x, V y) {
  return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a, b, _CMP_GT_OQ), y, x);
}
inline V shift_bits_left_52(V a) {
  return _mm512_castsi512_pd(_mm512_slli_epi64(_mm512_castpd_si512(a), 52));
}
#elif defined(__AVX2__)
constexpr int W = 4;
typedef __m256d V;
inline V load(const double* p) { return _mm256_load_pd(p); }
inline void store(double* p, V v) { _mm256_store_pd(p, v); }
inline V set1(double x) { return _mm256_set1_pd(x); }
inline V add(V a, V b) { return _mm256_add_pd(a, b); }
inline V sub(V a, V b) { return _mm256_sub_pd(a, b); }
inline V mul(V a, V b) { return _mm256_mul_pd(a, b); }
inline V div(V a, V b) { return _mm256_div_pd(a, b); }
inline V sqrt(V a) { return _mm256_sqrt_pd(a); }
#if defined(__FMA__)
inline V fmadd(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
#else
inline V fmadd(V a, V b, V c) { return add(mul(a, b), c); }
#endif
inline V max_keep_nan(V lo, V a) { return _mm256_max_pd(lo, a); }
inline V abs(V a) { return _mm256_andnot_pd(set1(-0.0), a); }
inline V one_if_gt(V a, V b) { return _mm256_and_pd(_mm256_cmp_pd(a, b, _CMP_GT_OQ), set1(1.0)); }
inline V select_gt(V a, V b, V x, V y) { return _mm256_blendv_pd(y, x, _mm256_cmp_pd(a, b, _CMP_GT_OQ)); }
inline V shift_bits_left_52(V a) {
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_castpd_si256(a), 52));
}
#elif defined(__SSE2__)  // the x86-64 baseline
constexpr int W = 2;
typedef __m128d V;
inline V load(const double* p) { return _mm_load_pd(p); }
inline void store(double* p, V v) { _mm_store_pd(p, v); }
inline V set1(double x) { return _mm_set1_pd(x); }
inline V add(V a, V b) { return _mm_add_pd(a, b); }
inline V sub(V a, V b) { return _mm_sub_pd(a, b); }
inline V mul(V a, V b) { return _mm_mul_pd(a, b); }
inline V div(V a, V b) { return _mm_div_pd(a, b); }
inline V sqrt(V a) { return _mm_sqrt_pd(a); }
#if defined(__FMA__)
inline V fmadd(V a, V b, V c) { return _mm_fmadd_pd(a, b, c); }
#else
inline V fmadd(V a, V b, V c) { return add(mul(a, b), c); }
#endif
inline V max_keep_nan(V lo, V a) { return _mm_max_pd(lo, a); }
inline V abs(V a) { return _mm_andnot_pd(set1(-0.0), a); }
inline V one_if_gt(V a, V b) { return _mm_and_pd(_mm_cmpgt_pd(a, b), set1(1.0)); }
inline V select_gt(V a, V b, V x, V y) {
  const V m = _mm_cmpgt_pd(a, b);
  return _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y));
}
inline V shift_bits_left_52(V a) { return _mm_castsi128_pd(_mm_slli_epi64(_mm_castpd_si128(a), 52)); }
#else  // portable scalar lanes (non-x86 builds)
constexpr int W = 1;
typedef double V;
inline V load(const double* p) { return *p; }
inline void store(double* p, V v) { *p = v; }
inline V set1(double x) { return x; }
inline V add(V a, V b) { return a + b; }
inline V sub(V a, V b) { return a - b; }
inline V mul(V a, V b) { return a * b; }
inline V div(V a, V b) { return a / b; }
inline V sqrt(V a) { return std::sqrt(a); }
inline V fmadd(V a, V b, V c) { return a * b + c; }
inline V max_keep_nan(V lo, V a) { return a < lo ? lo : a; }
inline V abs(V a) { return std::fabs(a); }
inline V one_if_gt(V a, V b) { return a > b ? 1.0 : 0.0; }
inline V select_gt(V a, V b, V x, V y) { return a > b ? x : y; }
inline V shift_bits_left_52(V a) {
  uint64_t bits;
  std::memcpy(&bits, &a, sizeof bits);
  bits <<= 52;
  std::memcpy(&a, &bits, sizeof bits);
  return a;
}
#endif
}  // namespace simd

using simd::V;
using simd::W;
constexpr int kBlock = kGuardChunk;  // points per block
constexpr int kVectors = kBlock / W;  // vectors per block row
static_assert(kBlock % 8 == 0, "a block is whole vectors at every width");

constexpr double kUnit = DBL_EPSILON / 2;  // u, the unit roundoff

// gamma_k = k u / (1 - k u), the classical bound of k successive roundings (Higham 3.1):
// prod (1 + d_i)^(+-1) over k roundings lies in [1 - gamma_k, 1 + gamma_k].
double gamma_bound(double k) { return k * kUnit / (1 - k * kUnit); }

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
inline V exp2_fast(V y) {
  using namespace simd;
  constexpr double kShifter = 0x1.8p52 + 1023;
  y = max_keep_nan(set1(-1021.0), y);
  const V kd = add(y, set1(kShifter));
  const V f = sub(y, sub(kd, set1(kShifter)));
  V p = set1(0x1.e8cac7351bb25p-32);           // ln2^11 / 11!
  p = fmadd(p, f, set1(0x1.e4cf5158b8ecap-28));  // ln2^10 / 10!
  p = fmadd(p, f, set1(0x1.b5253d395e7c4p-24));
  p = fmadd(p, f, set1(0x1.62c0223a5c824p-20));
  p = fmadd(p, f, set1(0x1.ffcbfc588b0c7p-17));
  p = fmadd(p, f, set1(0x1.430912f86c787p-13));
  p = fmadd(p, f, set1(0x1.5d87fe78a6731p-10));
  p = fmadd(p, f, set1(0x1.3b2ab6fba4e77p-7));
  p = fmadd(p, f, set1(0x1.c6b08d704a0c0p-5));
  p = fmadd(p, f, set1(0x1.ebfbdff82c58fp-3));
  p = fmadd(p, f, set1(0x1.62e42fefa39efp-1));   // ln2
  p = fmadd(p, f, set1(1.0));
  return mul(p, shift_bits_left_52(kd));
}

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
  for (int j = 0; j < SG; ++j) {
    double* row = kernel + size_t(k + j) * kBlock;
    for (int v = 0; v < VG; ++v) store(row + (vg + v) * W, exp2_fast(acc[j][v]));
  }
}

template <int NIN>
void kernel_rows(const double* sv_rows, const double* sv_scaled_norm, int n_sv, int n_in,
                 const double* s_block, const double* s_scaled_norm, double* kernel) {
  for (int vg = 0; vg < kVectors; vg += kDotVectors) {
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

template <int ROWS>
inline void partial_rows(const double* coef0, int n_sv, int n_c, const double* kernel_rows,
                         double* out0) {
  constexpr int VG = kVectors < 4 ? kVectors : 4;
  static_assert(kVectors % VG == 0, "whole tiles");
  for (int vg = 0; vg < kVectors; vg += VG)
    partial_tile<ROWS, VG>(coef0, n_sv, n_c, kernel_rows, vg, out0);
}

void class_partials(const SvmView& svm, const double* kernel, double* partial) {
  // Rows per tile: up to 6 with 32 vector registers (24 accumulators), else 2.
  constexpr int kMaxRows = W == 8 ? 6 : 2;
  const int n_coef = svm.n_class - 1, n_sv = svm.n_sv;
  for (int c = 0; c < svm.n_class; ++c) {
    const int start = svm.sv_start[c], n_c = svm.n_sv_per_class[c];
    const double* rows = kernel + size_t(start) * kBlock;
    double* out = partial + size_t(c) * n_coef * kBlock;
    for (int j = 0; j < n_coef;) {
      const int left = n_coef - j;
      const int take = left < kMaxRows ? left : kMaxRows;
      const double* coef = svm.sv_coef + size_t(j) * n_sv + start;
      double* o = out + size_t(j) * kBlock;
      switch (take) {
        case 6: partial_rows<kMaxRows >= 6 ? 6 : 1>(coef, n_sv, n_c, rows, o); break;
        case 5: partial_rows<kMaxRows >= 5 ? 5 : 1>(coef, n_sv, n_c, rows, o); break;
        case 4: partial_rows<kMaxRows >= 4 ? 4 : 1>(coef, n_sv, n_c, rows, o); break;
        case 3: partial_rows<kMaxRows >= 3 ? 3 : 1>(coef, n_sv, n_c, rows, o); break;
        case 2: partial_rows<2>(coef, n_sv, n_c, rows, o); break;
        default: partial_rows<1>(coef, n_sv, n_c, rows, o); break;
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
                const double* point_ok, const double* kernel_error, double* votes_memory,
                double* best_class, double* certain) {
  using namespace simd;
  const int n_class = NC > 0 ? NC : svm.n_class;
  const int n_coef = n_class - 1;
  const V one = set1(1.0), zero = set1(0.0);
  for (int v = 0; v < kVectors; ++v) {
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

// The fast path; see svm_guard.hpp. Requires n_class >= 2, n_sv >= 1.
//
// Bound. For a point s (standardised exactly as the exact path does, the same doubles)
// and a pair q = (a, b), let K^f_k, K^e_k be the fast and the exact path's kernel values
// and dec^f, dec^e their decision values. With e >= max_k |K^f_k - K^e_k| (below; both
// kernels are <= 1 + e) and A_q >= sum of |coef| over the pair's SVs (m <= n_sv terms):
//   |dec^f - dec^e| <= A_q e                                  (different kernels)
//                    + 2 gamma_{n_sv+2} A_q (1 + e)           (each path's sum, any order,
//                                                               products included)
//                    + 2 u (A_q (1 + e) + |rho_q|)           (each path's "- rho")
// and classify_fast uses twice that, alpha_q + beta_q e with alpha_q = 2 (2 gamma A_q +
// 2 u (A_q + |rho_q|)) and beta_q = 2 A_q (1 + 2 gamma + 2 u). Where |dec^f| exceeds it
// the signs agree, so the votes do; elsewhere the point is recomputed exactly.
// Kernel error e, per point (n = n_in, t = gamma |s - v|^2 exactly, R = |s| + max_k |v_k|):
//  - exact path: a^e = fl(-gamma fl(sum (s_i - v_i)^2)) = -t (1 + theta), |theta| <=
//    gamma_{n+3} (2 roundings from the difference squared, 1 from its product, n - 1 from
//    the sum, 1 from the scaling; all terms >= 0), so |a^e + t| <= gamma_{n+3} gamma R^2.
//  - fast path: y = gs + gv + sum_i s'_i v_i summed left to right (kernel_tile), with
//    c = fl(gamma fl(log2 e)) (|c ln2 - gamma| <= 2.1 u gamma), gs = fl(-c fl(|s|^2)),
//    gv = fl(-c fl(|v|^2)), s'_i = fl(2 c s_i): each of the n + 2 terms is within
//    gamma_{n+1} of its exact counterpart in -c (|s|^2 + |v|^2 - 2 s.v) = -c |s - v|^2 =: Y,
//    and their absolute values sum to <= c R^2 (1 + gamma_{n+1}) (Cauchy-Schwarz), so
//    the recursive sum (Higham (4.4): gamma_{n+1} times that) gives |y - Y| <= 2
//    gamma_{n+1} (1 + gamma_{n+1}) c R^2 <= gamma_{2n+2} c R^2; in natural-log units
//    |y ln2 + t| <= gamma R^2 (gamma_{2n+2} + 3 u).
//  - so the two arguments differ by <= x = gamma R^2 gamma_{3n+8}, both are <= x, and the
//    kernels by <= e^x (e^x - 1) <= x e^{2x} <= 3 x for x <= 1/2 (larger x: the point
//    falls back); exp errors: the fast one <= kGuardExpRelError 2^y + 4.5e-308 with
//    2^y <= e^x <= 1 + 2 x, std::exp's <= 2 u (glibc: < 1 ulp; its values are <= 1); the
//    absolute 1e-300 also takes any underflow (gradual, <= 2^-1075 per operation, times
//    at most max(|v_i|, gamma log2 e) <= 1.5e10 downstream: < 1e-311 per kernel).
//    Altogether e = 4 x + kGuardExpRelError + 4 u + 1e-300 (>= 3 x + E (1 + 2 x) + 2 u +
//    ...), and both kernels are <= 1 + e.
// Rounding of the bound itself: every quantity in it is built from nonnegative doubles
// by k additions, multiplications and square roots, each rounding by a factor in
// [1 - u, 1 + u]; the computed value is >= (1 - u)^k times the exact one, and the
// factors (1 + 2 gamma_k) applied below (one more rounding counted in k) restore an
// upper bound. So a point is certain only if |dec^f| > a true upper bound of
// |dec^f - dec^e|, and then sign(dec^f) = sign(dec^e).
// Inputs: a point with a non-finite or huge (sum |s_i| >= 1e100) standardised value falls
// back, so nothing overflows; the fast path runs only for 0 < gamma <= 1e10 and
// sum_i |v_i| <= 1e10 for every SV (standardised SVs are O(1); otherwise the whole batch
// takes the exact path).
// The kernel values of a point that falls back (its lane) are never used.
bool classify_fast(const SvmView& svm, const double* sv_rows, const double* inputs, int n_points,
                   int32_t* labels, ScratchArena& scratch) {
  using namespace simd;
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class, n_pairs = svm_pair_count(svm);
  const int n_coef = n_class - 1;
  ScratchScope scope(scratch);
  double* sv_scaled_norm = scratch.push<double>(n_sv);
  double* alpha = scratch.push<double>(n_pairs);
  double* beta = scratch.push<double>(n_pairs);
  double* s_block = scratch.push<double>(size_t(n_in) * kBlock);
  double* s_scaled_norm = scratch.push<double>(kBlock);
  double* kernel_error = scratch.push<double>(kBlock);
  double* point_ok = scratch.push<double>(kBlock);
  double* best_class = scratch.push<double>(kBlock);
  double* certain = scratch.push<double>(kBlock);
  double* kernel = scratch.push<double>(size_t(n_sv) * kBlock);
  double* partial = scratch.push<double>(size_t(n_class) * n_coef * kBlock);
  double* votes = scratch.push<double>(size_t(n_class) * 8);
  if (!votes) return false;
  // The fallback's exact-path scratch is pushed after ours (svm_scratch_bytes has both).

  const double u = kUnit;
  constexpr double kLog2e = 0x1.71547652b82fep0;
  const double c = svm.gamma * kLog2e;
  // V >= max_k |v_k|: the computed sqrt(fl(|v|^2)) is >= |v| / (1 + gamma_{n+2}), so
  // times (1 + 2 gamma_{n+2}), rounded, it is >= |v| (2 gamma (1 - u) - u >= gamma).
  // The same factor makes |s| <= fl(sqrt(fl(|s|^2)) (1 + 2 gamma_{n+2})) per point.
  const double norm_factor = 1 + 2 * gamma_bound(n_in + 2);
  double sv_max = 0;
  bool sv_bounded = true;
  for (int k = 0; k < n_sv; ++k) {
    const double* v = sv_rows + size_t(k) * n_in;
    double sum = 0, abs_sum = 0;
    for (int i = 0; i < n_in; ++i) {
      sum += v[i] * v[i];
      abs_sum += std::fabs(v[i]);
    }
    sv_bounded &= abs_sum <= 1e10;  // false for NaN, inf
    sv_scaled_norm[k] = -c * sum;
    const double norm = std::sqrt(sum) * norm_factor;
    sv_max = norm > sv_max ? norm : sv_max;
  }
  if (!(svm.gamma > 0 && svm.gamma <= 1e10 && sv_bounded))  // also catches NaN
    return svm_classify_exact(svm, sv_rows, inputs, n_points, labels, nullptr, scratch);
  // Per pair: A = sum |coef| over its SVs (an upper bound: times 1 + gamma_{n_sv+1}), then
  // alpha, beta (<= 8 more roundings of nonnegative terms: margin 1 + 2 gamma_12, which
  // also covers the two roundings of alpha + beta e in the vote loop).
  const double gamma_sum = gamma_bound(n_sv + 2);
  const double bound_margin = 1 + 2 * gamma_bound(12);
  {
    int q = 0;
    for (int a = 0; a < n_class; ++a)
      for (int b = a + 1; b < n_class; ++b, ++q) {
        double sum = 0;
        const double* coef_a = svm.sv_coef + size_t(b - 1) * n_sv;
        const double* coef_b = svm.sv_coef + size_t(a) * n_sv;
        for (int k = 0; k < svm.n_sv_per_class[a]; ++k) sum += std::fabs(coef_a[svm.sv_start[a] + k]);
        for (int k = 0; k < svm.n_sv_per_class[b]; ++k) sum += std::fabs(coef_b[svm.sv_start[b] + k]);
        const double A = sum * (1 + gamma_bound(n_sv + 1));
        const double rho = std::fabs(svm.rho[q]);
        alpha[q] = (2 * (2 * gamma_sum * A + 2 * u * (A + rho)) + 1e-300) * bound_margin;
        beta[q] = 2 * A * (1 + 2 * gamma_sum + 2 * u) * bound_margin;
      }
  }
  // Kernel error per point: e = 4 x + error_const, x = x_scale R^2 (margins: the
  // <= 2 n + 12 roundings of x and e from the exact inputs).
  const double error_margin = 1 + 2 * gamma_bound(2 * n_in + 16);
  const double error_const = (kGuardExpRelError + 4 * u + 1e-300) * error_margin;
  const double x_scale = svm.gamma * gamma_bound(3 * n_in + 8) * error_margin;
  long fallbacks = 0;

  for (int first = 0; first < n_points; first += kBlock) {
    const int count = n_points - first < kBlock ? n_points - first : kBlock;
    const double* x = inputs + size_t(first) * n_in;
    // Gather the block as [feature][point] (lanes beyond count repeat the last point),
    // then standardise exactly as the exact path does (same expression, same doubles).
    for (int p = 0; p < kBlock; ++p) {
      const double* xp = x + size_t(p < count ? p : count - 1) * n_in;
      for (int i = 0; i < n_in; ++i) s_block[size_t(i) * kBlock + p] = xp[i];
    }
    for (int i = 0; i < n_in; ++i) {
      const V mean = set1(svm.input_mean[i]), sd = set1(svm.input_std[i]);
      double* row = s_block + size_t(i) * kBlock;
      for (int v = 0; v < kVectors; ++v) store(row + v * W, div(sub(load(row + v * W), mean), sd));
    }
    // Per point: |s|^2, the finiteness test and the kernel error bound; then the scaled
    // coordinates s' = 2 c s (in place) and gs = -c |s|^2 for kernel_rows.
    for (int v = 0; v < kVectors; ++v) {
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
      case 1: kernel_rows<1>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, kernel); break;
      case 2: kernel_rows<2>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, kernel); break;
      case 3: kernel_rows<3>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, kernel); break;
      case 4: kernel_rows<4>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, kernel); break;
      default: kernel_rows<0>(sv_rows, sv_scaled_norm, n_sv, n_in, s_block, s_scaled_norm, kernel);
    }
    class_partials(svm, kernel, partial);
    switch (n_class) {  // votes in registers for the usual class counts
      case 2: vote_block<2>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 3: vote_block<3>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 4: vote_block<4>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 5: vote_block<5>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 6: vote_block<6>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 7: vote_block<7>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      case 8: vote_block<8>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain); break;
      default: vote_block<0>(svm, partial, alpha, beta, point_ok, kernel_error, votes, best_class, certain);
    }
    for (int p = 0; p < count; ++p) {
      if (certain[p] != 0) {
        labels[first + p] = svm.labels[int(best_class[p])];
      } else {
        ++fallbacks;
        if (!svm_classify_exact(svm, sv_rows, x + size_t(p) * n_in, 1, labels + first + p, nullptr,
                                scratch))
          return false;
      }
    }
  }
  t_fast_counts.points += n_points;
  t_fast_counts.fallbacks += fallbacks;
  return true;
}

}  // namespace

void svm_guard_exp2(const double* arguments, double* values, int n) {
  alignas(64) double in[W], out[W];
  for (int first = 0; first < n; first += W) {
    const int count = n - first < W ? n - first : W;
    for (int j = 0; j < W; ++j) in[j] = arguments[first + (j < count ? j : count - 1)];
    simd::store(out, exp2_fast(simd::load(in)));
    for (int j = 0; j < count; ++j) values[first + j] = out[j];
  }
}

bool svm_classify_fast(const SvmView& svm, const double* support_vector_rows,
                       const double* inputs, int n_points, int32_t* labels,
                       ScratchArena& scratch) {
  if (svm.n_class <= 1 || svm.n_sv == 0)
    return svm_classify_exact(svm, support_vector_rows, inputs, n_points, labels, nullptr, scratch);
  return classify_fast(svm, support_vector_rows, inputs, n_points, labels, scratch);
}

bool svm_classify(const SvmView& svm, const double* support_vector_rows, const double* inputs,
                  int n_points, int32_t* labels, double* decision_values, ScratchArena& scratch) {
  if (!kGuardFastDefault || decision_values || n_points < kGuardFastMin || svm.n_class <= 1 ||
      svm.n_sv == 0)
    return svm_classify_exact(svm, support_vector_rows, inputs, n_points, labels, decision_values,
                              scratch);
  return classify_fast(svm, support_vector_rows, inputs, n_points, labels, scratch);
}

}  // namespace hgp
