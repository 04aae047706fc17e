// svm_guard.hpp - the guard g(x, u): libsvm's C-SVC decision function with an RBF
// kernel (svm_predict_values / svm_predict of libsvm 3.x, svm.cpp) on flat arrays.
//
// Bit-for-bit parity with libsvm, given the same doubles and no FMA contraction
// (the library is compiled with -ffp-contract=off):
//  - inputs are standardised first, s_i = (xu_i - input_mean_i) / input_std_i;
//  - kernel K(s, sv) = exp(-gamma * sum_i (s_i - sv_i)^2), the sum in ascending
//    feature index i (libsvm's k_function walks the sparse nodes in index order);
//  - for each class pair (a, b), a < b, in libsvm's order (a outer, b inner):
//    dec = sum_{k in class a} sv_coef[b-1][k] K_k + sum_{k in class b} sv_coef[a][k] K_k
//          - rho[p], the two sums in ascending SV index; dec > 0 votes a, else b;
//  - the label is that of the class with most votes, ties to the lower class index.
// Vectorised across support vectors (distances) and across a block of query points
// (decision sums); no sum is ever reordered.
//
// Fast path with certified fallback (labels only, batches of >= kGuardFastMin points;
// svm_classify_fast forces it): blocks of kGuardChunk points, vectorised across the
// points with the widest vectors the CPU has (guard_fast_kernels.cpp on the active
// kernel path, kernel_table.hpp: AVX-512, AVX2 + FMA or SSE2), no GEMM and no packing. The kernel is 2^y with the exponent y = -gamma log2(e) |s - v|^2
// formed directly as gs + gv + sum_i s'_i v_i (gs = -c |s|^2, gv = -c |v|^2, s' = 2 c s,
// c = gamma log2(e); register tiles of 4 SVs x up to 32 points accumulated over the
// features), 2^y by the guard's own vectorised exp2 (svm_guard_exp2: proven relative
// error <= 1.8e-14, kGuardExpRelError = 1e-13); the decision sums per class (sv_coef
// rows of the class times its kernel rows) and the votes vectorised too. That reorders
// sums, so for every point and pair a rigorous bound B on |dec_fast - dec_libsvm| is
// formed (svm_guard.cpp, classify_fast: the exponent's rounding in both paths,
// gamma (|s| + max|v|)^2 gamma_{3n+8}, the exp error of both paths, summation error
// gamma_{m+2} sum |coef| of both orders, rho's subtraction, all times 2). A point whose
// |dec_fast| <= B for any pair (or that is not finite) is recomputed exactly by the
// libsvm-order path above; every other point's votes equal libsvm's because the sign of
// each decision value is certain. So labels stay identical to svm_predict. Decision
// values, when asked for, always come from the exact path.
#pragma once

#include <cstddef>
#include <cstdint>

#include "arena.hpp"
#include "kernel_table.hpp"
#include "model_view.hpp"

namespace hgp {

// Query points processed together (lanes of the decision sums).
constexpr int kGuardBlock = 8;
// Points per block of the fast path (kernel matrix n_sv x kGuardChunk in scratch; a
// multiple of 8, the AVX-512 width; 256-point rollout calls are 8 blocks), and the
// smallest batch that takes it: a short block computes only the tiles it fills (16 lanes
// with AVX2), each lane several times cheaper than an exact point's scalar exps, so from
// a few points on the fast path costs less.
constexpr int kGuardChunk = 32;
constexpr int kGuardFastMin = 4;
// svm_classify takes the fast path wherever it pays: every x86-64 build. With the SSE2
// baseline (2 lanes, no FMA) it is still 1.4-1.6x the exact lane-wise path on the served
// guards, whose cost is dominated by one scalar std::exp per (point, SV) (BENCHMARKS.md
// section 2). Elsewhere (no SSE2: portable scalar lanes) it is no faster.
#if defined(__SSE2__)
constexpr bool kGuardFastDefault = true;
#else
constexpr bool kGuardFastDefault = false;
#endif
// Relative error allowed for the fast path's exp2 (svm_guard_exp2): proven <= 1.8e-14
// in guard_fast_kernels.cpp (degree-11 Taylor polynomial of 2^f, |f| <= 1/2), measured <= 9e-15;
// 1e-13 leaves a factor 5 and only costs fallbacks within ~1e-9 of a boundary.
constexpr double kGuardExpRelError = 1e-13;

// Counters of the fast path since the last reset (benchmarks and tests).
struct GuardFastCounts {
  long points = 0;     // points classified by the fast path
  long fallbacks = 0;  // of which recomputed exactly
};
GuardFastCounts guard_fast_counts();
void reset_guard_fast_counts();

inline int svm_pair_count(const SvmView& svm) { return svm.n_class * (svm.n_class - 1) / 2; }

// Scratch bytes svm_classify needs.
size_t svm_scratch_bytes(const SvmView& svm);

// Labels (n_points) of the points inputs (n_in x n_points, column-major, raw
// unstandardised xu); decision_values (n_pairs x n_points) or nullptr.
// support_vector_rows: the support vectors transposed to (n_in x n_sv), one SV per
// contiguous column (made once per workspace by transpose_support_vectors).
// A one-class guard (n_sv == 0) always answers labels[0] and has no decision values.
// Returns false only when scratch is too small.
bool svm_classify(const SvmView& svm, const double* support_vector_rows,
                  const double* inputs, int n_points, int32_t* labels,
                  double* decision_values, ScratchArena& scratch);

// The fast path's tables of a guard (its doubles, and the tables computed into memory):
// the SVs' scaled norms and the bound coefficients of each pair, which depend on the
// model only. SV k's coordinate i is support_vectors[k sv_stride + i feature_stride].
// The loader derives them once (SvmView::fast_tables); a view without them has them
// computed per call into scratch.
size_t guard_fast_tables_doubles(const SvmView& svm);
void guard_fast_tables(const SvmView& svm, const double* support_vectors, int sv_stride, int feature_stride,
                       double* memory, GuardFastTables* tables);

// rows (n_in x n_sv) = the transpose of svm.support_vectors (n_sv x n_in).
void transpose_support_vectors(const SvmView& svm, double* rows);

// Floating-point operations per classified point (a multiply-add is 2, exp 1) of the
// exact path, and of the fast path (distance GEMM, kernel, per-class decision GEMMs).
double svm_flops_per_point(const SvmView& svm);
double svm_fast_flops_per_point(const SvmView& svm);

// Labels by the fast path with its exact fallback, whatever kGuardFastDefault says, on
// the active instruction-set path or a given one (tests run every path).
bool svm_classify_fast(const SvmView& svm, const double* support_vector_rows,
                       const double* inputs, int n_points, int32_t* labels,
                       ScratchArena& scratch);
bool svm_classify_fast_on(const KernelTable& kernels, const SvmView& svm,
                          const double* support_vector_rows, const double* inputs, int n_points,
                          int32_t* labels, ScratchArena& scratch);

// The fast path's 2^y on n arguments y <= 0.75 (or NaN): |value - 2^y| <=
// kGuardExpRelError 2^y + 1e-300 (tests).
void svm_guard_exp2(const double* arguments, double* values, int n);

// Labels by the exact libsvm-order path only (reference for tests and benchmarks).
bool svm_classify_exact(const SvmView& svm, const double* support_vector_rows,
                        const double* inputs, int n_points, int32_t* labels,
                        double* decision_values, ScratchArena& scratch);

}  // namespace hgp
