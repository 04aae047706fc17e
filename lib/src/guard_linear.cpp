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
//    3 gamma^2 R2 instead of gamma A. The remainder is |d|^2 times the smaller of the two.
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
// So |dec_lin - dec_libsvm| <= C0 + C1 |d| + |d|^2 min(gamma A, T0 + T1 |d| + T2 |d|^2) with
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
struct Linearisation {
  double* centre;  // (n_in) standardised
  double* value;   // (n_pairs) D
  double* grad;    // (n_pairs x n_in) G, one pair per row
  double* c0;      // (n_pairs) each: see the bound above
  double* c1;
  double* t_max;   // gamma A
  double* t0;
  double* t1;
  double* t2;
  bool usable = false;
};

size_t linearisation_bytes(const SvmView& svm) {
  const size_t n_pairs = size_t(svm_pair_count(svm)), n_in = size_t(svm.n_in);
  return aligned_bytes<double>(n_in) + 7 * aligned_bytes<double>(n_pairs) +
         aligned_bytes<double>(n_pairs * n_in);
}

// Per-class partial sums while the centre is linearised ([class][coefficient row]).
size_t partials_bytes(const SvmView& svm) {
  const size_t slots = size_t(svm.n_class) * size_t(svm.n_class - 1), n_in = size_t(svm.n_in);
  return 4 * aligned_bytes<double>(slots) + aligned_bytes<double>(slots * n_in) +
         aligned_bytes<double>(n_in);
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

bool linearise(const SvmView& svm, const double* sv_rows, const double* centre_raw,
               Linearisation& lin, ScratchArena& scratch) {
  const int n_in = svm.n_in, n_sv = svm.n_sv, n_class = svm.n_class, n_coef = n_class - 1;
  const int n_pairs = svm_pair_count(svm);
  lin.centre = scratch.push<double>(n_in);
  lin.value = scratch.push<double>(n_pairs);
  lin.grad = scratch.push<double>(size_t(n_pairs) * n_in);
  lin.c0 = scratch.push<double>(n_pairs);
  lin.c1 = scratch.push<double>(n_pairs);
  lin.t_max = scratch.push<double>(n_pairs);
  lin.t0 = scratch.push<double>(n_pairs);
  lin.t1 = scratch.push<double>(n_pairs);
  lin.t2 = scratch.push<double>(n_pairs);
  if (!lin.t2) return false;
  ScratchScope scope(scratch);  // the partial sums are needed only here
  const size_t slots = size_t(n_class) * n_coef;
  double* sum = scratch.push<double>(slots);      // sum alpha K
  double* abs_sum = scratch.push<double>(slots);  // sum |alpha|
  double* r1 = scratch.push<double>(slots);       // sum |alpha| |c - v|
  double* r2 = scratch.push<double>(slots);       // sum |alpha| |c - v|^2
  double* grad = scratch.push<double>(slots * n_in);
  double* diff = scratch.push<double>(n_in);
  if (!diff) return false;
  for (size_t j = 0; j < slots; ++j) sum[j] = abs_sum[j] = r1[j] = r2[j] = 0;
  for (size_t j = 0; j < slots * n_in; ++j) grad[j] = 0;

  const double gamma = svm.gamma;
  lin.usable = gamma > 0 && gamma <= 1e10;  // false for NaN
  for (int i = 0; i < n_in; ++i) {
    lin.centre[i] = (centre_raw[i] - svm.input_mean[i]) / svm.input_std[i];
    lin.usable &= std::isfinite(lin.centre[i]);
  }
  if (!lin.usable) return true;
  const double minus_two_gamma = -2 * gamma;
  const double norm_factor = 1 + 2 * rounding_gamma(n_in + 4);
  for (int cls = 0; cls < n_class; ++cls) {
    for (int k = svm.sv_start[cls]; k < svm.sv_start[cls] + svm.n_sv_per_class[cls]; ++k) {
      const double* v = sv_rows + size_t(k) * n_in;
      double d2 = 0;
      for (int i = 0; i < n_in; ++i) {
        diff[i] = lin.centre[i] - v[i];
        d2 += diff[i] * diff[i];
      }
      const double kernel = std::exp(-gamma * d2);
      const double distance = std::sqrt(d2) * norm_factor, distance2 = d2 * norm_factor;
      for (int j = 0; j < n_coef; ++j) {
        const double alpha = svm.sv_coef[size_t(j) * n_sv + k];
        const double term = alpha * kernel, weight = term * minus_two_gamma, a = std::fabs(alpha);
        const size_t slot = size_t(cls) * n_coef + j;
        sum[slot] += term;
        abs_sum[slot] += a;
        r1[slot] += a * distance;
        r2[slot] += a * distance2;
        double* g = grad + slot * n_in;
        for (int i = 0; i < n_in; ++i) g[i] += weight * diff[i];
      }
    }
  }

  const double u = kUnitRoundoff, gamma_n = rounding_gamma(n_in);
  const double e_kernel = rounding_gamma(n_in + 3) + 2 * u + 1e-300;
  const double margin = 1 + 2 * rounding_gamma(2 * n_in + 64);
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
      double g2 = 0;
      for (int i = 0; i < n_in; ++i) {
        const double g = grad[sa * n_in + i] + grad[sb * n_in + i];
        lin.grad[size_t(q) * n_in + i] = g;
        g2 += g * g;
      }
      const double m = svm.n_sv_per_class[a] + svm.n_sv_per_class[b];
      const double gamma_m = rounding_gamma(m + 1), gamma_m4 = rounding_gamma(m + 4);
      const double A = (abs_sum[sa] + abs_sum[sb]) * sum_margin;
      const double R1 = (r1[sa] + r1[sb]) * sum_margin, R2 = (r2[sa] + r2[sb]) * sum_margin;
      const double G = std::sqrt(g2) * margin;
      const double rho = std::fabs(svm.rho[q]);
      const double e_sum = A * e_kernel + gamma_m * A * (1 + e_kernel) + 1e-300;
      const double e_dec = e_sum + u * ((1 + gamma_m) * (1 + e_kernel) * A + rho);
      const double e_grad = 2 * gamma * (e_kernel + gamma_m4 * (1 + e_kernel)) * R1 + 1e-300;
      lin.c0[q] = 2 * (2 * e_dec + u * std::fabs(lin.value[q])) * margin;
      lin.c1[q] = 2 * (G * (3 * u + 2 * gamma_n) + e_grad) * margin;
      lin.t_max[q] = gamma * A * margin;
      lin.t0[q] = (gamma * (std::fabs(s_value) + e_sum) + 2 * gamma * gamma * R2) * margin;
      lin.t1[q] = 6 * gamma * gamma * R1 * margin;
      lin.t2[q] = 4 * gamma * gamma * A * margin;
      const bool finite = std::fabs(lin.value[q]) < 1e300 && G < 1e100 &&
                          std::isfinite(lin.c0[q]) && std::isfinite(lin.c1[q]) &&
                          std::isfinite(lin.t_max[q]) && std::isfinite(lin.t0[q]) &&
                          std::isfinite(lin.t1[q]) && std::isfinite(lin.t2[q]);
      lin.usable &= finite;
    }
  return true;
}

// Linearised decision values and bounds of `count` <= kLanes samples: decision and bound
// (n_pairs x kLanes, [pair][lane]); lanes beyond count repeat the last sample.
void evaluate_block(const SvmView& svm, const Linearisation& lin, const double* samples, int count,
                    double* delta, double* norm, double* norm2, double* decision, double* bound) {
  const int n_in = svm.n_in, n_pairs = svm_pair_count(svm);
  for (int l = 0; l < kLanes; ++l) {
    const double* x = samples + size_t(l < count ? l : count - 1) * n_in;
    for (int i = 0; i < n_in; ++i) {
      const double s = (x[i] - svm.input_mean[i]) / svm.input_std[i];  // the exact path's s
      delta[i * kLanes + l] = s - lin.centre[i];
    }
  }
  const double margin = 1 + 2 * rounding_gamma(2 * n_in + 64);
  for (int l = 0; l < kLanes; ++l) norm2[l] = 0;
  for (int i = 0; i < n_in; ++i)
    for (int l = 0; l < kLanes; ++l) norm2[l] += delta[i * kLanes + l] * delta[i * kLanes + l];
  for (int l = 0; l < kLanes; ++l) {
    // Not finite or too far for the products to stay finite: nothing is certain.
    const bool ok = norm2[l] < 1e200;
    norm[l] = ok ? std::sqrt(norm2[l]) * margin : INFINITY;
    norm2[l] = ok ? norm2[l] * margin : INFINITY;
  }
  for (int q = 0; q < n_pairs; ++q) {
    const double* g = lin.grad + size_t(q) * n_in;
    double* dec = decision + size_t(q) * kLanes;
    for (int l = 0; l < kLanes; ++l) dec[l] = 0;
    for (int i = 0; i < n_in; ++i)
      for (int l = 0; l < kLanes; ++l) dec[l] += g[i] * delta[i * kLanes + l];
    const double value = lin.value[q], c0 = lin.c0[q], c1 = lin.c1[q], t_max = lin.t_max[q];
    const double t0 = lin.t0[q], t1 = lin.t1[q], t2 = lin.t2[q];
    double* bq = bound + size_t(q) * kLanes;
    for (int l = 0; l < kLanes; ++l) {
      dec[l] += value;
      const double taylor = t0 + t1 * norm[l] + t2 * norm2[l];
      bq[l] = c0 + c1 * norm[l] + norm2[l] * (taylor < t_max ? taylor : t_max);
    }
  }
}

}  // namespace

size_t guard_linear_scratch_bytes(const SvmView& svm) {
  if (svm.n_class <= 1 || svm.n_sv == 0) return svm_scratch_bytes(svm);
  const size_t own = linearisation_bytes(svm) + block_bytes(svm) + gather_bytes(svm);
  const size_t during_linearise = linearisation_bytes(svm) + partials_bytes(svm);
  return (own > during_linearise ? own : during_linearise) + svm_scratch_bytes(svm);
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
  if (!linearise(svm, support_vector_rows, centre, lin, scratch)) return false;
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
  if (!lin.usable) {
    if (!svm_classify(svm, support_vector_rows, samples, n_samples, labels, nullptr, scratch))
      return false;
    tally.exact += n_samples;
    ++tally.whole_batches;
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
  const int probe_end = n_samples < kGuardLinearProbe ? n_samples : kGuardLinearProbe;
  int probe_uncertain = 0;
  for (int first = 0; first < n_samples; first += kLanes) {
    if (first == probe_end && probe_uncertain > kGuardLinearProbeMaxUncertain) {
      // The bound is useless here: the rest of the batch goes to the guard's path whole.
      if (!flush()) return false;
      if (!svm_classify(svm, support_vector_rows, samples + size_t(first) * n_in, n_samples - first,
                        labels + first, nullptr, scratch))
        return false;
      tally.exact += n_samples - first;
      ++tally.whole_batches;
      return true;
    }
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
      if (p < probe_end) ++probe_uncertain;
      const double* x = samples + size_t(p) * n_in;
      for (int i = 0; i < n_in; ++i) gathered[size_t(n_gathered) * n_in + i] = x[i];
      gathered_index[n_gathered++] = p;
      if (n_gathered == kGuardLinearGather && !flush()) return false;
    }
  }
  return flush();
}

}  // namespace hgp
