// simd.hpp - the one SIMD layer of the runtime's kernels: a vector V of W doubles and
// the operations the kernels use, for the instruction set the including translation unit
// is compiled for: AVX-512F (8 lanes), AVX2 + FMA (4), SSE2 (2, the x86-64 baseline), or
// one scalar lane elsewhere.
//
// Only the kernel sources that CMake compiles once per instruction set include it
// (kernel_table.hpp), and only inside their per-path namespace HGP_ISA_NAMESPACE: every
// function here then has a distinct symbol in each path, so the linker can never pick
// an AVX-512 copy of an inline function for the SSE2 path.
//
// V is GCC's vector type (the intrinsics' __m512d / __m256d / __m128d are vector
// extensions), so + - * and comparisons work lane by lane and with a scalar operand.
// Every lane performs exactly the scalar IEEE operation: with -ffp-contract=off no
// multiply and add are fused except by fmadd, the only operation whose rounding depends
// on the path (one rounding with FMA, two without).
#pragma once

#if defined(__SSE2__)
#include <immintrin.h>
#endif
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_pd() as the unused merge source and
// then warn about it at every call site (GCC PR 105593); nothing here is uninitialised.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <cstdint>
#include <cstring>
#include <type_traits>

#ifndef HGP_ISA_NAMESPACE
#error "simd.hpp is for the per-instruction-set kernel sources (HGP_ISA_NAMESPACE unset)"
#endif

namespace hgp {
namespace HGP_ISA_NAMESPACE {
namespace simd {

#if defined(__AVX512F__)
constexpr int W = 8;
constexpr const char* kPathName = "avx512";
typedef __m512d V;
typedef __m512i VI;  // 64-bit integer lanes
inline V load(const double* p) { return _mm512_load_pd(p); }
inline void store(double* p, V v) { _mm512_store_pd(p, v); }
inline V set1(double x) { return _mm512_set1_pd(x); }
inline V div(V a, V b) { return _mm512_div_pd(a, b); }
inline V sqrt(V a) { return _mm512_sqrt_pd(a); }
inline V fmadd(V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); }  // a b + c
// max(lo, a) by x86 rules: a when either is NaN, so a NaN argument stays NaN.
inline V max_keep_nan(V lo, V a) { return _mm512_max_pd(lo, a); }
// min(a, 0) with NaN -> 0 (x86 min returns its second operand for NaN).
inline V min_zero_nan_zero(V a) { return _mm512_min_pd(a, _mm512_setzero_pd()); }
inline V abs(V a) { return _mm512_abs_pd(a); }
inline V one_if_gt(V a, V b) {  // 1.0 where a > b (false for NaN), else 0.0
  return _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(a, b, _CMP_GT_OQ), set1(1.0));
}
inline V select_gt(V a, V b, V x, V y) {  // x where a > b, else y
  return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a, b, _CMP_GT_OQ), y, x);
}
inline V zero_if_lt(V a, V b, V x) {  // 0 where a < b, else x
  return _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(a, b, _CMP_NLT_UQ), x);
}
inline VI bits(V a) { return _mm512_castpd_si512(a); }
inline V from_bits(VI a) { return _mm512_castsi512_pd(a); }
inline VI and_bits(VI a, int64_t m) { return _mm512_and_si512(a, _mm512_set1_epi64(m)); }
inline VI add_bits(VI a, int64_t b) { return _mm512_add_epi64(a, _mm512_set1_epi64(b)); }
inline VI shift_right(VI a, int n) { return _mm512_srli_epi64(a, n); }
inline VI shift_left(VI a, int n) { return _mm512_slli_epi64(a, n); }
// table[index & 15] per lane (16 doubles, 64-byte aligned).
inline V lookup16(const double* table, VI index) {
  return _mm512_permutex2var_pd(load(table), index, load(table + 8));
}
#elif defined(__AVX2__)
constexpr int W = 4;
constexpr const char* kPathName = "avx2";
typedef __m256d V;
typedef __m256i VI;
inline V load(const double* p) { return _mm256_load_pd(p); }
inline void store(double* p, V v) { _mm256_store_pd(p, v); }
inline V set1(double x) { return _mm256_set1_pd(x); }
inline V div(V a, V b) { return _mm256_div_pd(a, b); }
inline V sqrt(V a) { return _mm256_sqrt_pd(a); }
#if defined(__FMA__)
inline V fmadd(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
#else
inline V fmadd(V a, V b, V c) { return _mm256_add_pd(_mm256_mul_pd(a, b), c); }
#endif
inline V max_keep_nan(V lo, V a) { return _mm256_max_pd(lo, a); }
inline V min_zero_nan_zero(V a) { return _mm256_min_pd(a, _mm256_setzero_pd()); }
inline V abs(V a) { return _mm256_andnot_pd(set1(-0.0), a); }
inline V one_if_gt(V a, V b) { return _mm256_and_pd(_mm256_cmp_pd(a, b, _CMP_GT_OQ), set1(1.0)); }
inline V select_gt(V a, V b, V x, V y) { return _mm256_blendv_pd(y, x, _mm256_cmp_pd(a, b, _CMP_GT_OQ)); }
inline V zero_if_lt(V a, V b, V x) { return _mm256_andnot_pd(_mm256_cmp_pd(a, b, _CMP_LT_OQ), x); }
inline VI bits(V a) { return _mm256_castpd_si256(a); }
inline V from_bits(VI a) { return _mm256_castsi256_pd(a); }
inline VI and_bits(VI a, int64_t m) { return _mm256_and_si256(a, _mm256_set1_epi64x(m)); }
inline VI add_bits(VI a, int64_t b) { return _mm256_add_epi64(a, _mm256_set1_epi64x(b)); }
inline VI shift_right(VI a, int n) { return _mm256_srli_epi64(a, n); }
inline VI shift_left(VI a, int n) { return _mm256_slli_epi64(a, n); }
inline V lookup16(const double* table, VI index) { return _mm256_i64gather_pd(table, index, 8); }
#elif defined(__SSE2__)
constexpr int W = 2;
constexpr const char* kPathName = "sse2";
typedef __m128d V;
typedef __m128i VI;
inline V load(const double* p) { return _mm_load_pd(p); }
inline void store(double* p, V v) { _mm_store_pd(p, v); }
inline V set1(double x) { return _mm_set1_pd(x); }
inline V div(V a, V b) { return _mm_div_pd(a, b); }
inline V sqrt(V a) { return _mm_sqrt_pd(a); }
#if defined(__FMA__)
inline V fmadd(V a, V b, V c) { return _mm_fmadd_pd(a, b, c); }
#else
inline V fmadd(V a, V b, V c) { return _mm_add_pd(_mm_mul_pd(a, b), c); }
#endif
inline V max_keep_nan(V lo, V a) { return _mm_max_pd(lo, a); }
inline V min_zero_nan_zero(V a) { return _mm_min_pd(a, _mm_setzero_pd()); }
inline V abs(V a) { return _mm_andnot_pd(set1(-0.0), a); }
inline V one_if_gt(V a, V b) { return _mm_and_pd(_mm_cmpgt_pd(a, b), set1(1.0)); }
inline V select_gt(V a, V b, V x, V y) {
  const V m = _mm_cmpgt_pd(a, b);
  return _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y));
}
inline V zero_if_lt(V a, V b, V x) { return _mm_andnot_pd(_mm_cmplt_pd(a, b), x); }
inline VI bits(V a) { return _mm_castpd_si128(a); }
inline V from_bits(VI a) { return _mm_castsi128_pd(a); }
inline VI and_bits(VI a, int64_t m) { return _mm_and_si128(a, _mm_set1_epi64x(m)); }
inline VI add_bits(VI a, int64_t b) { return _mm_add_epi64(a, _mm_set1_epi64x(b)); }
inline VI shift_right(VI a, int n) { return _mm_srli_epi64(a, n); }
inline VI shift_left(VI a, int n) { return _mm_slli_epi64(a, n); }
inline V lookup16(const double* table, VI index) {
  alignas(16) int64_t i[2];
  _mm_store_si128(reinterpret_cast<__m128i*>(i), index);
  return _mm_set_pd(table[i[1]], table[i[0]]);
}
#else  // portable scalar lane (non-x86 builds)
constexpr int W = 1;
constexpr const char* kPathName = "scalar";
typedef double V;
typedef int64_t VI;
inline V load(const double* p) { return *p; }
inline void store(double* p, V v) { *p = v; }
inline V set1(double x) { return x; }
inline V div(V a, V b) { return a / b; }
inline V sqrt(V a) { return __builtin_sqrt(a); }
inline V fmadd(V a, V b, V c) { return a * b + c; }
inline V max_keep_nan(V lo, V a) { return a < lo ? lo : a; }
inline V min_zero_nan_zero(V a) { return a < 0 ? a : 0.0; }
inline V abs(V a) { return __builtin_fabs(a); }
inline V one_if_gt(V a, V b) { return a > b ? 1.0 : 0.0; }
inline V select_gt(V a, V b, V x, V y) { return a > b ? x : y; }
inline V zero_if_lt(V a, V b, V x) { return a < b ? 0.0 : x; }
inline VI bits(V a) {
  VI r;
  std::memcpy(&r, &a, sizeof r);
  return r;
}
inline V from_bits(VI a) {
  V r;
  std::memcpy(&r, &a, sizeof r);
  return r;
}
inline VI and_bits(VI a, int64_t m) { return a & m; }
inline VI add_bits(VI a, int64_t b) { return int64_t(uint64_t(a) + uint64_t(b)); }
inline VI shift_right(VI a, int n) { return int64_t(uint64_t(a) >> n); }
inline VI shift_left(VI a, int n) { return int64_t(uint64_t(a) << n); }
inline V lookup16(const double* table, VI index) { return table[index]; }
#endif

// The sum of an eight (8 doubles) in the order every path sums one.
inline double sum_eight(const double* e) { return ((e[0] + e[1]) + (e[2] + e[3])) + ((e[4] + e[5]) + (e[6] + e[7])); }

// The sums of W eights, one per lane: parts[k (8 / W) + v] holds lanes v W .. v W + W - 1
// of eight k, and lane k of the result is ((e0 + e1) + (e2 + e3)) + ((e4 + e5) + (e6 + e7))
// of eight k, summed as sum_eight does.
inline V sum_eights(const V* parts) {
#if defined(__AVX512F__) || !defined(__SSE2__)
  alignas(64) double e[8 * W], sums[W];
  for (int k = 0; k < 8; ++k) store(e + k * W, parts[k]);
  for (int k = 0; k < W; ++k) sums[k] = sum_eight(e + 8 * k);
  return load(sums);
#elif defined(__AVX2__)
  V half[2];  // half[v]: (e_4v + e_4v+1) + (e_4v+2 + e_4v+3) of the four eights
  for (int v = 0; v < 2; ++v) {
    const V ab = _mm256_hadd_pd(parts[v], parts[2 + v]), cd = _mm256_hadd_pd(parts[4 + v], parts[6 + v]);
    half[v] = _mm256_permute2f128_pd(ab, cd, 0x20) + _mm256_permute2f128_pd(ab, cd, 0x31);
  }
  return half[0] + half[1];
#else
  V pair[4];  // pair[v]: e_2v + e_2v+1 of the two eights
  for (int v = 0; v < 4; ++v) pair[v] = _mm_unpacklo_pd(parts[v], parts[4 + v]) + _mm_unpackhi_pd(parts[v], parts[4 + v]);
  return (pair[0] + pair[1]) + (pair[2] + pair[3]);
#endif
}

inline V zero() { return set1(0.0); }
inline V add(V a, V b) { return a + b; }
inline V sub(V a, V b) { return a - b; }
inline V mul(V a, V b) { return a * b; }
inline V shift_bits_left_52(V a) { return from_bits(shift_left(bits(a), 52)); }

// A loaded vector kept in its register for its later uses: GCC otherwise folds the load
// into each use as a memory operand, one load per use, in loops bound by their loads. An
// empty asm the compiler must assume changes v; no instruction, no other effect.
inline V in_register(V v) {
#if defined(__AVX512F__)
  asm("" : "+v"(v));
#elif defined(__SSE2__)
  asm("" : "+x"(v));
#endif
  return v;
}

// The kernels' register blocking over `vectors` vectors: step(group, v) for v = 0, 4, 8, ...
// with group a std::integral_constant of 4, then one call with the 3, 2 or 1 left.
template <typename Step>
inline void in_groups_of_four(int vectors, Step&& step) {
  int v = 0;
  for (; v + 4 <= vectors; v += 4) step(std::integral_constant<int, 4>(), v);
  switch (vectors - v) {
    case 3: step(std::integral_constant<int, 3>(), v); break;
    case 2: step(std::integral_constant<int, 2>(), v); break;
    case 1: step(std::integral_constant<int, 1>(), v); break;
    default: break;
  }
}

}  // namespace simd
}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
