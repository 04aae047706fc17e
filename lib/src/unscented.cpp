// unscented.cpp - sigma points, weights and moments of the scaled unscented transform.
#include "unscented.hpp"

#include <cmath>
#include <cstdio>

#include "gaussian_merge.hpp"
#include "hgp/ut_params.h"

extern "C" hgp_status hgp_ut_params_check(int32_t n, const hgp_ut_params* ut, char* message,
                                          size_t capacity) {
  auto refuse = [&](const char* name, double value, double low, double high, const char* why) {
    if (message && capacity > 0)
      std::snprintf(message, capacity, "%s %g outside [%g, %g]%s", name, value, low, high, why);
    return HGP_ERR_BAD_REQUEST;
  };
  if (!ut || n <= 0) {
    if (message && capacity > 0) std::snprintf(message, capacity, "no UT parameters or no dimensions");
    return HGP_ERR_BAD_REQUEST;
  }
  if (ut->alpha == 0) return HGP_OK;
  // Written so that NaN fails every comparison.
  if (!(ut->alpha >= HGP_UT_ALPHA_MIN && ut->alpha <= HGP_UT_ALPHA_MAX))
    return refuse("ut_alpha", ut->alpha, HGP_UT_ALPHA_MIN, HGP_UT_ALPHA_MAX, " (0 selects the defaults)");
  if (!(ut->beta >= HGP_UT_BETA_MIN && ut->beta <= HGP_UT_BETA_MAX))
    return refuse("ut_beta", ut->beta, HGP_UT_BETA_MIN, HGP_UT_BETA_MAX, "");
  const double kappa_min = HGP_UT_KAPPA_MARGIN - n;
  if (!(ut->kappa >= kappa_min && ut->kappa <= HGP_UT_KAPPA_MAX)) {
    char why[96];
    std::snprintf(why, sizeof(why), " (n + kappa > 0, n = n_x + n_u = %d)", int(n));
    return refuse("ut_kappa", ut->kappa, kappa_min, HGP_UT_KAPPA_MAX, why);
  }
  return HGP_OK;
}

namespace hgp {

bool ut_weights(int dim, double alpha, double beta, double kappa, UtWeights* weights) {
  const hgp_ut_params given = {alpha, beta, kappa};
  if (hgp_ut_params_check(dim, &given, nullptr, 0) != HGP_OK) return false;
  if (alpha == 0) {
    alpha = 1;
    beta = 0;
    kappa = 2;
  }
  const double n = dim;
  const double lambda = alpha * alpha * (n + kappa) - n;
  if (!(n + lambda > 0)) return false;
  weights->dim = dim;
  weights->lambda = lambda;
  weights->spread = std::sqrt(n + lambda);
  weights->mean_centre = lambda / (n + lambda);
  weights->cov_centre = weights->mean_centre + 1 - alpha * alpha + beta;
  weights->other = 1 / (2 * (n + lambda));
  return true;
}

void ut_sigma_points(const UtWeights& weights, const double* mean, const double* factor,
                     double* points) {
  const int n = weights.dim;
  for (int i = 0; i < n; ++i) points[i] = mean[i];
  for (int c = 0; c < n; ++c) {
    double* plus = points + (1 + c) * n;
    double* minus = points + (1 + n + c) * n;
    const double* column = factor + c * n;
    for (int i = 0; i < n; ++i) {
      const double delta = weights.spread * column[i];
      plus[i] = mean[i] + delta;
      minus[i] = mean[i] - delta;
    }
  }
}

void ut_moments(const UtWeights& weights, int n_out, const double* outputs, double* mean,
                double* cov) {
  const int n_points = ut_point_count(weights.dim);
  for (int i = 0; i < n_out; ++i) {
    // Sum the 2n symmetric points first, then the centre: fewer roundings of large terms.
    double others = 0;
    for (int p = 1; p < n_points; ++p) others += outputs[p * n_out + i];
    mean[i] = weights.mean_centre * outputs[i] + weights.other * others;
  }
  for (int i = 0; i < n_out * n_out; ++i) cov[i] = 0;
  for (int p = 0; p < n_points; ++p) {
    const double w = p == 0 ? weights.cov_centre : weights.other;
    const double* y = outputs + p * n_out;
    for (int j = 0; j < n_out; ++j) {
      const double dj = y[j] - mean[j];
      const double wdj = w * dj;
      for (int i = j; i < n_out; ++i) cov[j * n_out + i] += (y[i] - mean[i]) * wdj;
    }
  }
  symmetrize_from_lower(n_out, cov);
}

void ut_expectation(const UtWeights& weights, int n_out, const double* values, double* out) {
  const int n_points = ut_point_count(weights.dim);
  for (int i = 0; i < n_out; ++i) {
    double others = 0;
    for (int p = 1; p < n_points; ++p) others += values[p * n_out + i];
    out[i] = weights.mean_centre * values[i] + weights.other * others;
  }
}

}  // namespace hgp
