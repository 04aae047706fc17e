// kernel_table.hpp - runtime instruction-set dispatch of the hot kernels.
//
// The kernel sources (gp_kernels.cpp, guard_fast_kernels.cpp, linearised_kernels.cpp) are compiled once per
// x86-64 path: SSE2 (the baseline every x86-64 CPU has), AVX2 + FMA, AVX-512F, each into
// its own namespace (hgp::isa_sse2, isa_avx2, isa_avx512) with its own table of function
// pointers. active_kernels() picks the widest path the CPU and the OS support (cpuid
// and XGETBV, through GCC's __builtin_cpu_supports) once per process, so one binary runs
// at full speed on every machine, as OpenBLAS and simdjson do. HGP_ISA=sse2|avx2|avx512
// in the environment asks for a narrower path (benchmarks and tests compare them); a
// path the CPU lacks is never chosen. Builds for other architectures have one path.
//
// The kernels take plain pointers and view structs and call no inline function shared
// with other translation units (tests/lib/test_kernel_table.cpp checks the objects'
// symbols), so no instruction of a wider path can leak into a narrower one through the
// linker's choice among inline copies.
#pragma once

#include <cstddef>
#include <cstdint>

#include "model_view.hpp"

namespace hgp {

// Scratch of one gp_predict call (gp_predict_scratch_bytes), P = padded points.
struct GpPredictArrays {
  double* centred_queries;     // (P x n_in) column-major
  double* weighted_inducing;   // (n_in x m): D^2 (z - c)
  double* inverse_lengthscale; // (n_in)
  double* query_half_norm;     // (P)
  double* inducing_half_norm;  // (m)
  double* kernel;              // (P x m) column-major, then the solves in place
  double* inverse_diagonal;    // (m)
  double* row;                 // (P) mean accumulator
  double* accumulator;         // (P) |V|^2
  double* accumulator_w;       // (P) |W|^2
  // The shared-kernel expectation (shared_kernel.hpp):
  double* point_weight;        // (P) the points' weights, 0 in the padding
  double* weighted_kernel;     // (P x m) w_p v_p
  double* gram;                // (m x m) G, lower triangle
};

// Scratch of one gp_linearise call (gp_linearise_scratch_bytes), M = inducing points
// padded to a multiple of 8.
struct GpLineariseArrays {
  double* offsets;             // (n_in x M): z_j - x of the output in hand, by coordinate
  double* kernel;              // (M): |D (z_j - x)|^2, then k(x, z_j), then the substitutions
  double* weighted_kernel;     // (M): weights_j k(x, z_j)
  double* kernel_by_output;    // (m x P): k_d(x, z_j) of every output d, then the substitutions
  double* weighted_by_output;  // (m x P): weights_j k_d(x, z_j) of every output d
  double* norms_by_output;     // (2 x P): |V|^2, |W|^2 of every output
  double* inverse_diagonal;    // (m)
};

// The guard's fast path for blocks of kGuardChunk points (svm_guard.cpp has the bound
// these constants carry): per point the winning class index and whether every pair's
// sign is certain (1.0 / 0.0).
struct GuardFastBlock {
  const double* sv_rows;         // (n_in x n_sv): one SV per contiguous column
  const double* sv_scaled_norm;  // (n_sv): -c |v|^2
  const double* alpha;           // (n_pairs) bound coefficients
  const double* beta;            // (n_pairs)
  double sv_max, norm_factor, x_scale, error_margin, error_const, c;
  double* s_block;        // (n_in x kGuardChunk): the block, standardised, then scaled
  double* s_scaled_norm;  // (kGuardChunk)
  double* kernel_error;   // (kGuardChunk)
  double* point_ok;       // (kGuardChunk)
  double* best_class;     // (kGuardChunk) out
  double* certain;        // (kGuardChunk) out
  double* kernel;         // (n_sv x kGuardChunk)
  double* partial;        // (n_class (n_class - 1) x kGuardChunk)
  double* votes;          // (n_class x 8)
};

struct KernelTable {
  const char* path;  // "avx512", "avx2", "sse2" or "scalar": the vectors it was compiled for
  // gp_predict's work after the scratch is laid out (gp_predict.hpp has the contract);
  // pairs > 0: the queries are a UT's 2 pairs + 1 sigma points (gp_predict_expected).
  void (*gp_predict)(const GpView& gp, const double* queries, int n_points, int padded, int pairs,
                     bool include_noise, double* mean, double* variance, int n_variance_points,
                     const GpPredictArrays& scratch);
  // Means at every point and the weighted sum of the predictive variances of a GP with
  // a shared kernel (gp_predict.hpp: gp_predict_expected).
  void (*gp_predict_shared)(const GpView& gp, const double* queries, int n_points, int padded,
                            int pairs, const double* weights, int n_variance_points, bool include_noise,
                            double* mean, double* expected_variance,
                            const GpPredictArrays& scratch);
  // Mean, Jacobian and predictive variance at one point (gp_predict.hpp: gp_linearise).
  void (*gp_linearise)(const GpView& gp, const double* query, bool include_noise, double* mean,
                       double* jacobian, int jacobian_stride, double* variance,
                       const GpLineariseArrays& scratch);
  // One fast-path block of `count` <= kGuardChunk raw points (n_in x count): lanes beyond
  // count repeat the last point.
  void (*guard_fast_block)(const SvmView& svm, const GuardFastBlock& block, const double* points,
                           int count);
  // 2^y as the fast guard computes it, for n arguments (tests of its error bound).
  void (*guard_exp2)(const double* arguments, double* values, int n);
  // The first-order moments (linearised_propagation.hpp: linearised_moments).
  void (*linearised_moments)(int n, int d, bool adds_state, const double* mu, const double* factor,
                             const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                             double* cov);
};

enum class KernelPath { kSse2 = 0, kAvx2, kAvx512, kScalar, kCount };

// The table of the best path this CPU supports (or HGP_ISA's narrower choice).
const KernelTable& active_kernels();
// The table of a path, or nullptr when this build lacks it or the CPU cannot run it.
const KernelTable* kernels_for(KernelPath path);
// "avx512 (of sse2 avx2 avx512)": the path running and the paths this CPU could run.
const char* kernel_path_description();

}  // namespace hgp
