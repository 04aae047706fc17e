// guard_linear.cpp - the guard's decision values linearised at a component's centre,
// with a rigorous bound to libsvm's; uncertain samples go to svm_classify.
#include "guard_linear.hpp"

#include <cmath>

#include "rounding_bounds.hpp"
#include "svm_guard.hpp"

namespace hgp {

// Bound. Notation: n = n_in; for a pair q = (a, b) the m = n_sv_a + n_sv_b support
// vectors v_k with coefficients alpha_k (the stored doubles libsvm also holds), rho the
// pair's offset; s, c the standardised sample and centre (doubles: s exactly as the exact
// path and libsvm's caller form it, c formed the same way and then used as it is); d = s - c;
// u the unit roundoff, gamma_k = k u / (1 - k u) (Higham 3.1). Real-valued:
//   K_k(x) = exp(-gamma |x - v_k|^2),  S(x) = sum_k alpha_k K_k(x),  f(x) = S(x) - rho,
// A = sum_k |alpha_k|, R1 = sum_k |alpha_k| |c - v_k|, R2 = sum_k |alpha_k| |c - v_k|^2.
// dec_lin = fl(D + fl(G . fl(s - c))) with D, G the computed f(c), grad f(c). Then
//   |dec_lin - dec_libsvm| <= |dec_lin - f(s)| + |f(s) - dec_libsvm|,
// and each part is bounded as follows.
//
// 1. Taylor remainder. The Hessian of K_k at x, r = x - v_k, t = gamma |r|^2, is
//    e^-t (4 gamma^2 r r^T - 2 gamma I): eigenvalue 2 gamma e^-t (2t - 1) along r and
//    -2 gamma e^-t across it. |2t - 1| e^-t <= 1 for t >= 0 (it is 1 at t = 0, below 1 on
//    [0, 1/2], and on t > 1/2 its maximum is 2 e^-3/2 < 1 at t = 3/2), so
//    |H_k| <= 2 gamma, |H_f| <= 2 gamma A everywhere, and on the segment from c to s
//    (Taylor with integral remainder, weight 1 - tau integrating to 1/2)
//      |f(s) - f(c) - grad f(c) . d| <= 1/2 sup |H_f| |d|^2 <= gamma A |d|^2.
//    Sharper for small gamma: H_f(x) = -2 gamma S(x) I + 4 gamma^2 sum_k alpha_k K_k r r^T,
//    with |S(x) - S(c)| <= sum |alpha_k| sup |grad K_k| |d| <= 2 gamma |d| (R1 + A |d|)
//    (|grad K_k| = 2 gamma K_k |r| <= 2 gamma (|c - v_k| + |d|)) and the second term
//    <= 4 gamma^2 sum |alpha_k| (|c - v_k| + |d|)^2, so
//      1/2 sup |H_f| <= gamma |S(c)| + 2 gamma^2 R2 + 6 gamma^2 R1 |d| + 4 gamma^2 A |d|^2,
//    which, since sum_k alpha_k = 0 in a trained pair and then |S(c)| ~ gamma R2, is about
//    3 gamma^2 R2 instead of gamma A.
// 1b. Sharper for few inputs (n <= kCurvatureMaxInputs, where M below costs little): to
//    third order, f(s) = f(c) + grad f(c) . d + 1/2 d^T H_f(c) d + R3 with |R3| <= 1/6
//    sup |D^3 f [h, h, h]| |d|^3 over unit h. Along a line, K_k = e^{-gamma b^2}
//    e^{-gamma (a + tau)^2} (a = r . h, b^2 = |r|^2 - a^2), whose third derivative is
//    gamma^{3/2} (12 y - 8 y^3) e^{-y^2} (the Hermite H3, y = sqrt(gamma) (a + tau)); its
//    largest modulus is 3.904 (at y^2 = (12 - sqrt 96) / 8; the other critical point gives
//    1.06), so |R3| <= 4/6 gamma^{3/2} A |d|^3 <= 0.67 gamma^{3/2} A |d|^3. And
//    |H_f(c)| <= 2 gamma |S(c)| + 4 gamma^2 |M|_F, M = sum_k alpha_k K_k r_k r_k^T: its
//    computed entries (products and sums of m terms: gamma_{m+5}, kernels: e_K) are within
//    E_M = (e_K + gamma_{m+5} (1 + e_K)) R2 of the real ones in Frobenius norm (each term's
//    |r_k||r_k|^T has norm |r_k|^2). So the remainder is <= |d|^2 (Q0 + Q1 |d|), Q0 =
//    gamma (|S_computed| + E_S) + 2 gamma^2 (|M_computed|_F + E_M), Q1 = 0.67 gamma^{3/2} A,
//    which keeps the cancellation between the coefficients that 1 gives up.
//    The remainder is |d|^2 times the smallest of the three.
// 2. Kernel rounding (both libsvm's and the centre's, same expression): the computed
//    squared distance is |r|^2 (1 + theta), |theta| <= gamma_{n+2} (difference, square,
//    n - 1 additions of nonnegative terms), the scaled one -t (1 + theta'), |theta'| <=
//    gamma_{n+3} =: g; |e^{-t(1 + theta')} - e^-t| <= t g e^{-t (1 - g)} <= g / (e (1 - g))
//    <= g / 2 for every t; std::exp adds <= 2 u (under one ulp, values <= 1) and an
//    underflow <= 1e-300. So every computed kernel is within e_K = g + 2 u + 1e-300 of
//    the real one and <= 1 + e_K.
// 3. |dec_libsvm(s) - f(s)| (and |D - f(c)|, the centre's decision value summed per class
//    and then per pair: any order of the same m products): the kernels differ by A e_K;
//    the m products and their sum round by gamma_{m+1} A (1 + e_K); "- rho" by
//    u ((1 + gamma_{m+1}) (1 + e_K) A + |rho|); so E_dec = A e_K + gamma_{m+1} A (1 + e_K)
//    + u ((1 + gamma_{m+1})(1 + e_K) A + |rho|) + 1e-300 (underflows), and |S_computed - S(c)|
//    <= E_S = A e_K + gamma_{m+1} A (1 + e_K) + 1e-300.
// 4. Gradient at c: grad f(c) = sum_k -2 gamma alpha_k K_k (c - v_k); the computed term
//    fl(fl(fl(alpha_k K_k') (-2 gamma)) fl(c_i - v_ki)) (-2 gamma exact) is the real one
//    with K_k' in place of K_k times (1 + theta), |theta| <= gamma_4, and the sum of m
//    terms adds gamma_m: per component |G_i - grad_i| <= 2 gamma sum |alpha_k| |c_i - v_ki|
//    (e_K + gamma_{m+4} (1 + e_K)), so |G - grad f(c)| <= E_G = 2 gamma (e_K + gamma_{m+4}
//    (1 + e_K)) R1 (triangle inequality over k), + 1e-300.
// 5. Per sample: fl(s_i - c_i) = d_i (1 + delta), so |d| <= |d'| / (1 - u) for the computed
//    d'; the dot product rounds by gamma_n |G| |d'|; |G . (d' - d)| <= u |G| |d|; the last
//    addition by u (|D| + (1 + gamma_n) |G| |d'|); the error of G contributes E_G |d|.
// So |dec_lin - dec_libsvm| <= C0 + C1 |d| + |d|^2 min(gamma A, T0 + T1 |d| + T2 |d|^2,
// Q0 + Q1 |d|) with
//   C0 = 2 (E_dec [libsvm] + E_dec [centre] + u |D|),  C1 = 2 (|G| (3 u + 2 gamma_n) + E_G),
//   T0 = gamma (|S_computed| + E_S) + 2 gamma^2 R2,  T1 = 6 gamma^2 R1,  T2 = 4 gamma^2 A,
// the rounding terms doubled for slack. Computing the bound: A, R1, R2 (sums of up to
// n_sv nonnegative terms) are first made upper bounds by 1 + 2 gamma_{n_sv+8}; then every
// coefficient, |G| and the per-sample |d| and |d|^2 are formed from nonnegative doubles by
// at most K = 2 n + 64 roundings each (including sqrt, and the 7 operations that evaluate the
// polynomial), each a factor in [1 - u, 1 + u]; the margin factor 1 + 2 gamma_K applied
// to each (K counts that multiplication too) makes every computed input of the polynomial,
// and hence its computed value, >= the real quantity it bounds (|c - v_k| and |c - v_k|^2
// from the computed squared distance likewise). A sample is certain only if
// |dec_lin_q| > B_q for every pair: then libsvm's decision value has dec_lin's (nonzero)
// sign, it votes as libsvm does, and the label (most votes, ties to the lower class) is
// libsvm's.
// Ranges: the linearisation is used only for 0 < gamma <= 1e10, a finite centre with
// |D| < 1e300, |G| < 1e100 and finite coefficients (else the batch goes to svm_classify),
// and a sample only where |d'|^2 < 1e200 (false for NaN and inf), so no product or sum of
// dec_lin overflows; gradual underflow loses <= 2^-1075 per operation, inside the 1e-300
// terms.

namespace {

constexpr int kLanes = 8;  // samples evaluated together (vectorised across them)

// The centre's linearisation: per pair its decision value, gradient and bound coefficients.
// Made in two steps: the kernels, decision values and every coefficient but c1 (n_sv x n_in
// work), then the gradients and c1 pair by pair ((n_sv_a + n_sv_b) x n_in each), so that a
// batch whose first pairs already show the bound useless does not pay for the rest.
struct Linearisation {
  double* centre;  // (n_in) standardised
  double* diff;    // (n_sv x n_in) computed c - v_k, one SV per row
  double* kernel;  // (n_sv) computed K_k at the centre
  double* value;   // (n_pairs) D
  double* grad;    // (n_pairs x n_in) G, one pair per row (pair_gradient)
  double* c0;      // (n_pairs) each: see the bound above
  double* c1;      // (pair_gradient; before it, E_G)
  double* t_max;   // gamma A
  double* t0;
  double* t1;
  double* t2;
  double* q0;      // (n_pairs) the curvature-at-the-centre remainder (1b), inf when not formed
  double* q1;
  bool usable = false;
};

size_t linearisation_bytes(const SvmView& svm) {
  const size_t n_pairs = size_t(svm_pair_count(svm)), n_in = size_t(svm.n_in);
  const size_t n_sv = size_t(svm.n_sv);
  return aligned_bytes<double>(n_in) + aligned_bytes<double>(n_sv * n_in) +
         aligned_bytes<double>(n_sv) + 9 * aligned_bytes<double>(n_pairs) +
         aligned_bytes<double>(n_pairs * n_in);
}

// Per-class partial sums while the centre is linearised ([class][coefficient row]).
size_t partials_bytes(const SvmView& svm) {
  const size_t slots = size_t(svm.n_class) * size_t(svm.n_class - 1);
  return 4 * aligned_bytes<double>(slots) + aligned_bytes<double>(size_t(svm.n_sv));
}

// The probe's samples: standardised differences and norms (kLanes-sample blocks), flags.
size_t probe_bytes(const SvmView& svm) {
  return aligned_bytes<double>(size_t(svm.n_in) * kGuardLinearProbe) +
         3 * aligned_bytes<double>(kGuardLinearProbe);
}

size_t block_bytes(const SvmView& svm) {
  const size_t n_pairs = size_t(svm_pair_count(svm)), n_in = size_t(svm.n_in);
  return aligned_bytes<double>(n_in * kLanes) + 2 * aligned_bytes<double>(kLanes) +
         2 * aligned_bytes<double>(n_pairs * kLanes);
}

size_t gather_bytes(const SvmView& svm) {
  return aligned_bytes<double>(size_t(svm.n_in) * kGuardLinearGather) +
         2 * aligned_bytes<int32_t>(kGuardLinearGather) + aligned_bytes<int32_t>(size_t(svm.n_class));
}

double bound_margin(int n_in) { return 1 + 2 * rounding_gamma(2 * n_in + 64); }

// Inputs up to which the centre's curvature matrix is formed (its cost per SV and pair,
// n_in (n_in + 1) / 2, stays within 4.5x the gradient's n_in).
constexpr int kCurvatureMaxInputs = 8;

// |M|_F of pair (a, b)'s M = sum_k alpha_k K_k r_k r_k^T at the centre (the computed kernels
// and differences), n_in <= kCurvatureMaxInputs.
double curvature_norm(const SvmView& svm, const Linearisation& lin, int a, int b) {
  const int n_in = svm.n_in, n_sv = svm.n_sv;
  double m[kCurvatureMaxInputs * (kCurvatureMaxInputs + 1) / 2] = {};  // upper triangle by rows
  for (int side = 0; side < 2; ++side) {
    const int cls = side == 0 ? a : b;
    const double* coef = svm.sv_coef + size_t(side == 0 ? b - 1 : a) * n_sv;  // libsvm's rows
    for (int k = svm.sv_start[cls]; k < svm.sv_start[cls] + svm.n_sv_per_class[cls]; ++k) {
      const double weight = coef[k] * lin.kernel[k];
      const double* r = lin.diff + size_t(k) * n_in;
      int e = 0;
      for (int i = 0; i < n_in; ++i) {
        const double wi = weight * r[i];
        for (int j = i; j < n_in; ++j) m[e++] += wi * r[j];
      }
    }
  }
  double sum = 0;
  int e = 0;
  for (int i = 0; i < n_in; ++i)
    for (int j = i; j < n_in; ++j, ++e) sum += (i == j ? 1 : 2) * m[e] * m[e];
  return std::sqrt(sum);
}

// First step: the centre, its kernels, decision values and the coefficients of the bound
// but c1. Returns false only when scratch is too small.
bool linearise_values(const SvmView& svm, const double* sv_rows, const double* centre_raw,
                      Linearisation& lin, ScratchArena& scratch) {
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class, n_coef = n_class - 1;
  const int n_pairs = svm_pair_count(svm);
  lin.centre = scratch.push<double>(n_in);
  lin.diff = scratch.push<double>(size_t(n_sv) * n_in);
  lin.kernel = scratch.push<double>(n_sv);
  lin.value = scratch.push<double>(n_pairs);
  lin.grad = scratch.push<double>(size_t(n_pairs) * n_in);
  lin.c0 = scratch.push<double>(n_pairs);
  lin.c1 = scratch.push<double>(n_pairs);
  lin.t_max = scratch.push<double>(n_pairs);
  lin.t0 = scratch.push<double>(n_pairs);
  lin.t1 = scratch.push<double>(n_pairs);
  lin.t2 = scratch.push<double>(n_pairs);
  lin.q0 = scratch.push<double>(n_pairs);
  lin.q1 = scratch.push<double>(n_pairs);
  if (!lin.q1) return false;
  ScratchScope scope(scratch);  // the partial sums are needed only here
  const size_t slots = size_t(n_class) * n_coef;
  double* sum = scratch.push<double>(slots);      // sum alpha K
  double* abs_sum = scratch.push<double>(slots);  // sum |alpha|
  double* r1 = scratch.push<double>(slots);       // sum |alpha| |c - v|
  double* r2 = scratch.push<double>(slots);       // sum |alpha| |c - v|^2
  double* dist2 = scratch.push<double>(n_sv);     // computed |c - v|^2 per SV
  if (!dist2) return false;
  for (size_t j = 0; j < slots; ++j) sum[j] = abs_sum[j] = r1[j] = r2[j] = 0;

  const double gamma = svm.gamma;
  lin.usable = gamma > 0 && gamma <= 1e10;  // false for NaN
  for (int i = 0; i < n_in; ++i) {
    lin.centre[i] = (centre_raw[i] - svm.input_mean[i]) / svm.input_std[i];
    lin.usable &= std::isfinite(lin.centre[i]);
  }
  if (!lin.usable) return true;
  for (int k = 0; k < n_sv; ++k) {
    const double* v = sv_rows + size_t(k) * n_in;
    double* r = lin.diff + size_t(k) * n_in;
    double d2 = 0;
    for (int i = 0; i < n_in; ++i) {
      r[i] = lin.centre[i] - v[i];
      d2 += r[i] * r[i];
    }
    dist2[k] = d2;
    lin.kernel[k] = std::exp(-gamma * d2);
  }
  const double norm_factor = 1 + 2 * rounding_gamma(n_in + 4);
  for (int cls = 0; cls < n_class; ++cls) {
    double* sum_c = sum + size_t(cls) * n_coef;
    double* abs_c = abs_sum + size_t(cls) * n_coef;
    double* r1_c = r1 + size_t(cls) * n_coef;
    double* r2_c = r2 + size_t(cls) * n_coef;
    for (int k = svm.sv_start[cls]; k < svm.sv_start[cls] + svm.n_sv_per_class[cls]; ++k) {
      const double kernel = lin.kernel[k];
      const double distance = std::sqrt(dist2[k]) * norm_factor, distance2 = dist2[k] * norm_factor;
      for (int j = 0; j < n_coef; ++j) {
        const double alpha = svm.sv_coef[size_t(j) * n_sv + k], a = std::fabs(alpha);
        sum_c[j] += alpha * kernel;
        abs_c[j] += a;
        r1_c[j] += a * distance;
        r2_c[j] += a * distance2;
      }
    }
  }

  const double u = kUnitRoundoff;
  const double e_kernel = rounding_gamma(n_in + 3) + 2 * u + 1e-300;
  const double margin = bound_margin(n_in);
  // A, R1, R2 are sums of up to n_sv nonnegative terms (each computed with <= 4
  // roundings): times this they are upper bounds before the margin above is applied.
  const double sum_margin = 1 + 2 * rounding_gamma(n_sv + 8);
  int q = 0;
  for (int a = 0; a < n_class; ++a)
    for (int b = a + 1; b < n_class; ++b, ++q) {
      // Pair (a, b): class a's SVs use coefficient row b - 1, class b's row a (libsvm).
      const size_t sa = size_t(a) * n_coef + (b - 1), sb = size_t(b) * n_coef + a;
      const double s_value = sum[sa] + sum[sb];
      lin.value[q] = s_value - svm.rho[q];
      const double m = svm.n_sv_per_class[a] + svm.n_sv_per_class[b];
      const double gamma_m = rounding_gamma(m + 1), gamma_m4 = rounding_gamma(m + 4);
      const double A = (abs_sum[sa] + abs_sum[sb]) * sum_margin;
      const double R1 = (r1[sa] + r1[sb]) * sum_margin, R2 = (r2[sa] + r2[sb]) * sum_margin;
      const double rho = std::fabs(svm.rho[q]);
      const double e_sum = A * e_kernel + gamma_m * A * (1 + e_kernel) + 1e-300;
      const double e_dec = e_sum + u * ((1 + gamma_m) * (1 + e_kernel) * A + rho);
      const double e_grad = 2 * gamma * (e_kernel + gamma_m4 * (1 + e_kernel)) * R1 + 1e-300;
      lin.c0[q] = 2 * (2 * e_dec + u * std::fabs(lin.value[q])) * margin;
      lin.c1[q] = e_grad;
      lin.t_max[q] = gamma * A * margin;
      lin.t0[q] = (gamma * (std::fabs(s_value) + e_sum) + 2 * gamma * gamma * R2) * margin;
      lin.t1[q] = 6 * gamma * gamma * R1 * margin;
      lin.t2[q] = 4 * gamma * gamma * A * margin;
      lin.q0[q] = INFINITY;
      lin.q1[q] = 0;
      if (n_in <= kCurvatureMaxInputs) {
        const double e_curvature = (e_kernel + rounding_gamma(m + 5) * (1 + e_kernel)) * R2;
        const double curvature = curvature_norm(svm, lin, a, b) * margin + e_curvature;
        lin.q0[q] = (gamma * (std::fabs(s_value) + e_sum) + 2 * gamma * gamma * curvature) * margin;
        lin.q1[q] = 0.67 * gamma * std::sqrt(gamma) * A * margin;
      }
      lin.usable &= std::fabs(lin.value[q]) < 1e300 && std::isfinite(lin.c0[q]) &&
                    std::isfinite(e_grad) && std::isfinite(lin.t_max[q]) &&
                    std::isfinite(lin.t0[q]) && std::isfinite(lin.t1[q]) && std::isfinite(lin.t2[q]);
    }
  return true;
}

// Pair q = (a, b)'s gradient (the first step's kernels and differences; class a's SVs,
// then class b's) and c1; clears lin.usable if they are too large.
void pair_gradient(const SvmView& svm, Linearisation& lin, int q, int a, int b) {
  const int n_in = svm.n_in, n_sv = svm.n_sv;
  const double minus_two_gamma = -2 * svm.gamma;
  double* g = lin.grad + size_t(q) * n_in;
  for (int i = 0; i < n_in; ++i) g[i] = 0;
  for (int side = 0; side < 2; ++side) {
    const int cls = side == 0 ? a : b;
    const double* coef = svm.sv_coef + size_t(side == 0 ? b - 1 : a) * n_sv;  // libsvm's rows
    for (int k = svm.sv_start[cls]; k < svm.sv_start[cls] + svm.n_sv_per_class[cls]; ++k) {
      const double weight = coef[k] * lin.kernel[k] * minus_two_gamma;
      const double* r = lin.diff + size_t(k) * n_in;
      for (int i = 0; i < n_in; ++i) g[i] += weight * r[i];
    }
  }
  double g2 = 0;
  for (int i = 0; i < n_in; ++i) g2 += g[i] * g[i];
  const double margin = bound_margin(n_in);
  const double G = std::sqrt(g2) * margin;
  const double u = kUnitRoundoff, gamma_n = rounding_gamma(n_in);
  lin.c1[q] = 2 * (G * (3 * u + 2 * gamma_n) + lin.c1[q]) * margin;  // c1 held E_G
  lin.usable &= G < 1e100 && std::isfinite(lin.c1[q]);
}

bool linearise(const SvmView& svm, const double* sv_rows, const double* centre_raw,
               Linearisation& lin, ScratchArena& scratch) {
  if (!linearise_values(svm, sv_rows, centre_raw, lin, scratch)) return false;
  int q = 0;
  for (int a = 0; a < svm.n_class && lin.usable; ++a)
    for (int b = a + 1; b < svm.n_class; ++b, ++q) pair_gradient(svm, lin, q, a, b);
  return true;
}

// The standardised differences d' = s - c of `count` <= kLanes samples ([feature][lane];
// lanes beyond count repeat the last sample) and upper bounds of |d| and |d|^2 (inf where
// d' is not finite or too long for the products to stay finite).
void sample_deltas(const SvmView& svm, const Linearisation& lin, const double* samples, int count,
                   double* delta, double* norm, double* norm2) {
  const int n_in = svm.n_in;
  for (int l = 0; l < kLanes; ++l) {
    const double* x = samples + size_t(l < count ? l : count - 1) * n_in;
    for (int i = 0; i < n_in; ++i) {
      const double s = (x[i] - svm.input_mean[i]) / svm.input_std[i];  // the exact path's s
      delta[i * kLanes + l] = s - lin.centre[i];
    }
  }
  const double margin = bound_margin(n_in);
  for (int l = 0; l < kLanes; ++l) norm2[l] = 0;
  for (int i = 0; i < n_in; ++i)
    for (int l = 0; l < kLanes; ++l) norm2[l] += delta[i * kLanes + l] * delta[i * kLanes + l];
  for (int l = 0; l < kLanes; ++l) {
    const bool ok = norm2[l] < 1e200;  // false for NaN
    norm[l] = ok ? std::sqrt(norm2[l]) * margin : INFINITY;
    norm2[l] = ok ? norm2[l] * margin : INFINITY;
  }
}

// The Taylor remainder's bound over |d|^2 (1, 1b or the smallest), at |d| <= norm,
// |d|^2 <= norm2.
inline double remainder_factor(const Linearisation& lin, int q, double norm, double norm2) {
  double factor = lin.t0[q] + lin.t1[q] * norm + lin.t2[q] * norm2;
  const double curvature = lin.q0[q] + lin.q1[q] * norm;
  if (curvature < factor) factor = curvature;
  return lin.t_max[q] < factor ? lin.t_max[q] : factor;
}

// Whether the linearised value of pair q at one sample (its difference d' at stride
// `stride`, norms as sample_deltas makes them) is certain: |dec_lin| > B (false for NaN).
bool pair_certain(const Linearisation& lin, int n_in, int q, const double* delta, int stride,
                  double norm, double norm2) {
  const double* g = lin.grad + size_t(q) * n_in;
  double dot = 0;
  for (int i = 0; i < n_in; ++i) dot += g[i] * delta[i * stride];
  const double dec = dot + lin.value[q];
  const double bound = lin.c0[q] + lin.c1[q] * norm + norm2 * remainder_factor(lin, q, norm, norm2);
  return std::fabs(dec) > bound;
}

// Linearised decision values and bounds of `count` <= kLanes samples: decision and bound
// (n_pairs x kLanes, [pair][lane]); lanes beyond count repeat the last sample.
void evaluate_block(const SvmView& svm, const Linearisation& lin, const double* samples, int count,
                    double* delta, double* norm, double* norm2, double* decision, double* bound) {
  const int n_in = svm.n_in, n_pairs = svm_pair_count(svm);
  sample_deltas(svm, lin, samples, count, delta, norm, norm2);
  // Dot products two pairs at a time, accumulated in registers (each delta row loaded once).
  for (int q = 0; q < n_pairs; q += 2) {
    const bool two = q + 1 < n_pairs;
    const double* g0 = lin.grad + size_t(q) * n_in;
    const double* g1 = two ? g0 + n_in : g0;
    double acc0[kLanes] = {}, acc1[kLanes] = {};
    for (int i = 0; i < n_in; ++i) {
      const double a = g0[i], b = g1[i];
      const double* di = delta + i * kLanes;
      for (int l = 0; l < kLanes; ++l) {
        acc0[l] += a * di[l];
        acc1[l] += b * di[l];
      }
    }
    for (int l = 0; l < kLanes; ++l) {
      decision[size_t(q) * kLanes + l] = acc0[l];
      if (two) decision[size_t(q + 1) * kLanes + l] = acc1[l];
    }
  }
  for (int q = 0; q < n_pairs; ++q) {
    const double value = lin.value[q], c0 = lin.c0[q], c1 = lin.c1[q];
    double* dec = decision + size_t(q) * kLanes;
    double* bq = bound + size_t(q) * kLanes;
    for (int l = 0; l < kLanes; ++l) {
      dec[l] += value;
      bq[l] = c0 + c1 * norm[l] + norm2[l] * remainder_factor(lin, q, norm[l], norm2[l]);
    }
  }
}

}  // namespace

size_t guard_linear_scratch_bytes(const SvmView& svm) {
  if (svm.n_class <= 1 || svm.n_sv == 0) return svm_scratch_bytes(svm);
  const size_t after = block_bytes(svm) + gather_bytes(svm) + probe_bytes(svm) + svm_scratch_bytes(svm);
  const size_t during = partials_bytes(svm);  // released before the rest is pushed
  return linearisation_bytes(svm) + (after > during ? after : during);
}

bool guard_linearised_decisions(const SvmView& svm, const double* support_vector_rows,
                                const double* centre, const double* samples, int n_samples,
                                double* decision, double* bound, ScratchArena& scratch) {
  if (svm.n_class <= 1 || svm.n_sv == 0) return true;
  ScratchScope scope(scratch);
  Linearisation lin;
  if (!linearise(svm, support_vector_rows, centre, lin, scratch)) return false;
  const int n_in = svm.n_in, n_pairs = svm_pair_count(svm);
  double* delta = scratch.push<double>(size_t(n_in) * kLanes);
  double* norm = scratch.push<double>(kLanes);
  double* norm2 = scratch.push<double>(kLanes);
  double* dec = scratch.push<double>(size_t(n_pairs) * kLanes);
  double* bnd = scratch.push<double>(size_t(n_pairs) * kLanes);
  if (!bnd) return false;
  for (int first = 0; first < n_samples; first += kLanes) {
    const int count = n_samples - first < kLanes ? n_samples - first : kLanes;
    evaluate_block(svm, lin, samples + size_t(first) * n_in, count, delta, norm, norm2, dec, bnd);
    for (int l = 0; l < count; ++l)
      for (int q = 0; q < n_pairs; ++q) {
        const size_t out = size_t(first + l) * n_pairs + q;
        decision[out] = dec[q * kLanes + l];
        bound[out] = lin.usable && bnd[q * kLanes + l] == bnd[q * kLanes + l] ? bnd[q * kLanes + l]
                                                                              : INFINITY;
      }
  }
  return true;
}

bool guard_classify_linearised(const SvmView& svm, const double* support_vector_rows,
                               const double* centre, const double* samples, int n_samples,
                               int32_t* labels, GuardLinearCounts* counts, ScratchArena& scratch) {
  GuardLinearCounts local;
  GuardLinearCounts& tally = counts ? *counts : local;
  if (n_samples <= 0) return true;
  if (svm.n_class <= 1 || svm.n_sv == 0) {
    if (!svm_classify(svm, support_vector_rows, samples, n_samples, labels, nullptr, scratch))
      return false;
    tally.exact += n_samples;
    return true;
  }
  ScratchScope scope(scratch);
  Linearisation lin;
  if (!linearise_values(svm, support_vector_rows, centre, lin, scratch)) return false;
  const int n_in = svm.n_in, n_pairs = svm_pair_count(svm), n_class = svm.n_class;
  double* delta = scratch.push<double>(size_t(n_in) * kLanes);
  double* norm = scratch.push<double>(kLanes);
  double* norm2 = scratch.push<double>(kLanes);
  double* dec = scratch.push<double>(size_t(n_pairs) * kLanes);
  double* bnd = scratch.push<double>(size_t(n_pairs) * kLanes);
  double* gathered = scratch.push<double>(size_t(n_in) * kGuardLinearGather);
  int32_t* gathered_index = scratch.push<int32_t>(kGuardLinearGather);
  int32_t* gathered_label = scratch.push<int32_t>(kGuardLinearGather);
  int32_t* votes = scratch.push<int32_t>(size_t(n_class));
  if (!votes) return false;
  double* probe_delta = scratch.push<double>(size_t(n_in) * kGuardLinearProbe);
  double* probe_norm = scratch.push<double>(kGuardLinearProbe);
  double* probe_norm2 = scratch.push<double>(kGuardLinearProbe);
  double* probe_open = scratch.push<double>(kGuardLinearProbe);  // 1: certain so far
  if (!probe_open) return false;
  // The gradients pair by pair, each tried on the first kGuardLinearProbe samples at once:
  // as soon as too many of them are uncertain the batch goes to svm_classify whole.
  const bool probing = lin.usable && n_samples >= kGuardLinearProbe;
  for (int first = 0; probing && first < kGuardLinearProbe; first += kLanes) {
    sample_deltas(svm, lin, samples + size_t(first) * n_in, kLanes, probe_delta + size_t(first) * n_in,
                  probe_norm + first, probe_norm2 + first);
    for (int l = 0; l < kLanes; ++l) probe_open[first + l] = 1;
  }
  int probe_uncertain = 0, formed = 0;
  for (int a = 0, q = 0; a < n_class; ++a)
    for (int b = a + 1; b < n_class && lin.usable && probe_uncertain <= kGuardLinearProbeMaxUncertain;
         ++b, ++q) {
      pair_gradient(svm, lin, q, a, b);
      ++formed;
      for (int p = 0; probing && p < kGuardLinearProbe; ++p) {
        const double* d = probe_delta + size_t(p / kLanes) * n_in * kLanes + p % kLanes;
        if (probe_open[p] != 0 && !pair_certain(lin, n_in, q, d, kLanes, probe_norm[p], probe_norm2[p])) {
          probe_open[p] = 0;
          ++probe_uncertain;
        }
      }
    }
  if (!lin.usable || probe_uncertain > kGuardLinearProbeMaxUncertain) {
    // No linearisation, or a useless bound: the batch goes whole.
    if (!svm_classify(svm, support_vector_rows, samples, n_samples, labels, nullptr, scratch))
      return false;
    tally.exact += n_samples;
    ++tally.whole_batches;
    tally.screened += lin.usable && formed < n_pairs;
    return true;
  }

  int n_gathered = 0;
  auto flush = [&]() {
    if (n_gathered == 0) return true;
    if (!svm_classify(svm, support_vector_rows, gathered, n_gathered, gathered_label, nullptr, scratch))
      return false;
    for (int j = 0; j < n_gathered; ++j) labels[gathered_index[j]] = gathered_label[j];
    tally.exact += n_gathered;
    n_gathered = 0;
    return true;
  };
  for (int first = 0; first < n_samples; first += kLanes) {
    const int count = n_samples - first < kLanes ? n_samples - first : kLanes;
    evaluate_block(svm, lin, samples + size_t(first) * n_in, count, delta, norm, norm2, dec, bnd);
    for (int l = 0; l < count; ++l) {
      bool certain = true;
      for (int c = 0; c < n_class; ++c) votes[c] = 0;
      int q = 0;
      for (int a = 0; a < n_class && certain; ++a)
        for (int b = a + 1; b < n_class; ++b, ++q) {
          const double value = dec[q * kLanes + l];
          // NaN compares false: uncertain.
          if (!(std::fabs(value) > bnd[q * kLanes + l])) {
            certain = false;
            break;
          }
          ++votes[value > 0 ? a : b];  // dec > 0 votes a, else b (libsvm)
        }
      const int p = first + l;
      if (certain) {
        int best = 0;
        for (int c = 1; c < n_class; ++c)
          if (votes[c] > votes[best]) best = c;
        labels[p] = svm.labels[best];
        ++tally.linear;
        continue;
      }
      const double* x = samples + size_t(p) * n_in;
      for (int i = 0; i < n_in; ++i) gathered[size_t(n_gathered) * n_in + i] = x[i];
      gathered_index[n_gathered++] = p;
      if (n_gathered == kGuardLinearGather && !flush()) return false;
    }
  }
  return flush();
}

double guard_linear_flops_per_point(const SvmView& svm) {
  const double n_in = svm.n_in, pairs = svm.n_class * (svm.n_class - 1) / 2.0;
  return 2 * n_in + 3 * n_in + pairs * (2 * n_in + 4);
}

}  // namespace hgp
