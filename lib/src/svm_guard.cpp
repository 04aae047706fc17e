// svm_guard.cpp - libsvm's RBF one-vs-one decision function on flat arrays.
#include "svm_guard.hpp"


#include <cfloat>
#include <cmath>
#include <cstring>

#include "kernel_table.hpp"
#include "rounding_bounds.hpp"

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

size_t guard_fast_tables_doubles(const SvmView& svm) { return size_t(svm.n_sv) + 2 * size_t(svm_pair_count(svm)); }

void guard_fast_tables(const SvmView& svm, const double* support_vectors, int sv_stride, int feature_stride,
                       double* memory, GuardFastTables* tables) {
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class;
  double* sv_scaled_norm = memory;
  double* alpha = memory + n_sv;
  double* beta = alpha + svm_pair_count(svm);
  const double u = kUnitRoundoff;
  constexpr double kLog2e = 0x1.71547652b82fep0;
  const double c = svm.gamma * kLog2e;
  // V >= max_k |v_k|: the computed sqrt(fl(|v|^2)) is >= |v| / (1 + gamma_{n+2}), so
  // times (1 + 2 gamma_{n+2}), rounded, it is >= |v| (2 gamma (1 - u) - u >= gamma).
  // The same factor makes |s| <= fl(sqrt(fl(|s|^2)) (1 + 2 gamma_{n+2})) per point.
  const double norm_factor = 1 + 2 * rounding_gamma(n_in + 2);
  double sv_max = 0;
  bool sv_bounded = true;
  for (int k = 0; k < n_sv; ++k) {
    const double* v = support_vectors + size_t(k) * sv_stride;
    double sum = 0, abs_sum = 0;
    for (int i = 0; i < n_in; ++i) {
      const double vi = v[size_t(i) * feature_stride];
      sum += vi * vi;
      abs_sum += std::fabs(vi);
    }
    sv_bounded &= abs_sum <= 1e10;  // false for NaN, inf
    sv_scaled_norm[k] = -c * sum;
    const double norm = std::sqrt(sum) * norm_factor;
    sv_max = norm > sv_max ? norm : sv_max;
  }
  // Per pair: A = sum |coef| over its SVs (an upper bound: times 1 + gamma_{n_sv+1}), then
  // alpha, beta (<= 8 more roundings of nonnegative terms: margin 1 + 2 gamma_12, which
  // also covers the two roundings of alpha + beta e in the vote loop).
  const double gamma_sum = rounding_gamma(n_sv + 2);
  const double bound_margin = 1 + 2 * rounding_gamma(12);
  int q = 0;
  for (int a = 0; a < n_class; ++a)
    for (int b = a + 1; b < n_class; ++b, ++q) {
      double sum = 0;
      const double* coef_a = svm.sv_coef + size_t(b - 1) * n_sv;
      const double* coef_b = svm.sv_coef + size_t(a) * n_sv;
      for (int k = 0; k < svm.n_sv_per_class[a]; ++k) sum += std::fabs(coef_a[svm.sv_start[a] + k]);
      for (int k = 0; k < svm.n_sv_per_class[b]; ++k) sum += std::fabs(coef_b[svm.sv_start[b] + k]);
      const double A = sum * (1 + rounding_gamma(n_sv + 1));
      const double rho = std::fabs(svm.rho[q]);
      alpha[q] = (2 * (2 * gamma_sum * A + 2 * u * (A + rho)) + 1e-300) * bound_margin;
      beta[q] = 2 * A * (1 + 2 * gamma_sum + 2 * u) * bound_margin;
    }
  tables->sv_scaled_norm = sv_scaled_norm;
  tables->alpha = alpha;
  tables->beta = beta;
  tables->sv_max = sv_max;
  tables->c = c;
  tables->norm_factor = norm_factor;
  tables->usable = svm.gamma > 0 && svm.gamma <= 1e10 && sv_bounded;  // also catches NaN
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

constexpr int kBlock = kGuardChunk;  // points per block of the fast path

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
bool classify_fast(const KernelTable& kernels, const SvmView& svm, const double* sv_rows,
                   const double* inputs, int n_points, int32_t* labels, ScratchArena& scratch) {
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class;
  const int n_coef = n_class - 1;
  ScratchScope scope(scratch);
  GuardFastTables tables = svm.fast_tables;
  if (!tables.sv_scaled_norm) {  // a view the loader did not make (tests): the same tables now
    double* memory = scratch.push<double>(guard_fast_tables_doubles(svm));
    if (!memory) return false;
    guard_fast_tables(svm, sv_rows, n_in, 1, memory, &tables);
  }
  GuardFastBlock block;
  block.s_block = scratch.push<double>(size_t(n_in) * kBlock);
  block.s_scaled_norm = scratch.push<double>(kBlock);
  block.kernel_error = scratch.push<double>(kBlock);
  block.point_ok = scratch.push<double>(kBlock);
  block.best_class = scratch.push<double>(kBlock);
  block.certain = scratch.push<double>(kBlock);
  block.kernel = scratch.push<double>(size_t(n_sv) * kBlock);
  block.partial = scratch.push<double>(size_t(n_class) * n_coef * kBlock);
  block.votes = scratch.push<double>(size_t(n_class) * 8);
  if (!block.votes) return false;
  // The fallback's exact-path scratch is pushed after ours (svm_scratch_bytes has both).
  if (!tables.usable) return svm_classify_exact(svm, sv_rows, inputs, n_points, labels, nullptr, scratch);
  const double u = kUnitRoundoff;
  const double c = tables.c;
  const double norm_factor = tables.norm_factor;
  // Kernel error per point: e = 4 x + error_const, x = x_scale R^2 (margins: the
  // <= 2 n + 12 roundings of x and e from the exact inputs).
  const double error_margin = 1 + 2 * rounding_gamma(2 * n_in + 16);
  const double error_const = (kGuardExpRelError + 4 * u + 1e-300) * error_margin;
  const double x_scale = svm.gamma * rounding_gamma(3 * n_in + 8) * error_margin;
  long fallbacks = 0;

  block.sv_rows = sv_rows;
  block.sv_scaled_norm = tables.sv_scaled_norm;
  block.alpha = tables.alpha;
  block.beta = tables.beta;
  block.sv_max = tables.sv_max;
  block.norm_factor = norm_factor;
  block.x_scale = x_scale;
  block.error_margin = error_margin;
  block.error_const = error_const;
  block.c = c;
  for (int first = 0; first < n_points; first += kBlock) {
    const int count = n_points - first < kBlock ? n_points - first : kBlock;
    const double* x = inputs + size_t(first) * n_in;
    kernels.guard_fast_block(svm, block, x, count);
    for (int p = 0; p < count; ++p) {
      if (block.certain[p] != 0) {
        labels[first + p] = svm.labels[int(block.best_class[p])];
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
  active_kernels().guard_exp2(arguments, values, n);
}

bool svm_classify_fast(const SvmView& svm, const double* support_vector_rows,
                       const double* inputs, int n_points, int32_t* labels,
                       ScratchArena& scratch) {
  return svm_classify_fast_on(active_kernels(), svm, support_vector_rows, inputs, n_points, labels,
                              scratch);
}

bool svm_classify_fast_on(const KernelTable& kernels, const SvmView& svm,
                          const double* support_vector_rows, const double* inputs, int n_points,
                          int32_t* labels, ScratchArena& scratch) {
  if (svm.n_class <= 1 || svm.n_sv == 0)
    return svm_classify_exact(svm, support_vector_rows, inputs, n_points, labels, nullptr, scratch);
  return classify_fast(kernels, svm, support_vector_rows, inputs, n_points, labels, scratch);
}

bool svm_classify(const SvmView& svm, const double* support_vector_rows, const double* inputs,
                  int n_points, int32_t* labels, double* decision_values, ScratchArena& scratch) {
  if (!kGuardFastDefault || decision_values || n_points < kGuardFastMin || svm.n_class <= 1 ||
      svm.n_sv == 0)
    return svm_classify_exact(svm, support_vector_rows, inputs, n_points, labels, decision_values,
                              scratch);
  return classify_fast(active_kernels(), svm, support_vector_rows, inputs, n_points, labels, scratch);
}

}  // namespace hgp
