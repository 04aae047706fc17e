// gaussian_merge.cpp - semidefinite Cholesky, counted jitter repair, moment matching.
#include "gaussian_merge.hpp"

#include <cmath>

namespace hgp {

FactorResult psd_cholesky(int n, const double* a, double* lower) {
  double max_diag = 0;
  for (int i = 0; i < n; ++i) {
    const double d = a[i * n + i];
    if (!(d == d)) return FactorResult::kIndefinite;  // NaN
    if (d > max_diag) max_diag = d;
  }
  const double zero_threshold = kPivotZeroTolerance * max_diag;
  const double negative_threshold = -kPivotNegativeTolerance * max_diag;
  FactorResult result = FactorResult::kPositiveDefinite;
  for (int j = 0; j < n; ++j) {
    double* column_j = lower + j * n;
    for (int i = 0; i < j; ++i) column_j[i] = 0;
    // Left-looking: pivot = a_jj - sum_k L_jk^2, in ascending k.
    double pivot = a[j * n + j];
    for (int k = 0; k < j; ++k) {
      const double l_jk = lower[k * n + j];
      pivot -= l_jk * l_jk;
    }
    if (!(pivot == pivot) || pivot < negative_threshold || (max_diag == 0 && pivot < 0))
      return FactorResult::kIndefinite;
    if (pivot <= zero_threshold) {
      // A PSD matrix with a zero pivot has a zero residual column (Cauchy-Schwarz);
      // a clearly non-zero one means the matrix is indefinite.
      const double residual_limit = std::sqrt(kPivotNegativeTolerance) * max_diag;
      for (int i = j + 1; i < n; ++i) {
        double s = a[j * n + i];
        for (int k = 0; k < j; ++k) s -= lower[k * n + i] * lower[k * n + j];
        if (!(std::fabs(s) <= residual_limit)) return FactorResult::kIndefinite;
      }
      for (int i = j; i < n; ++i) column_j[i] = 0;
      result = FactorResult::kSemidefinite;
      continue;
    }
    const double l_jj = std::sqrt(pivot);
    column_j[j] = l_jj;
    // Four rows' sums at once (four independent chains over k), each still in ascending k.
    int i = j + 1;
    for (; i + 4 <= n; i += 4) {
      double s0 = a[j * n + i], s1 = a[j * n + i + 1], s2 = a[j * n + i + 2], s3 = a[j * n + i + 3];
      for (int k = 0; k < j; ++k) {
        const double* column_k = lower + k * n;
        const double l_jk = column_k[j];
        s0 -= column_k[i] * l_jk;
        s1 -= column_k[i + 1] * l_jk;
        s2 -= column_k[i + 2] * l_jk;
        s3 -= column_k[i + 3] * l_jk;
      }
      column_j[i] = s0 / l_jj;
      column_j[i + 1] = s1 / l_jj;
      column_j[i + 2] = s2 / l_jj;
      column_j[i + 3] = s3 / l_jj;
    }
    for (; i < n; ++i) {
      double s = a[j * n + i];
      for (int k = 0; k < j; ++k) s -= lower[k * n + i] * lower[k * n + j];
      column_j[i] = s / l_jj;
    }
  }
  return result;
}

void symmetrize_from_lower(int n, double* a) {
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i) a[i * n + j] = a[j * n + i];
}

bool factor_covariance(int n, double* cov, double* lower, PsdRepairCounts* counts) {
  symmetrize_from_lower(n, cov);
  if (psd_cholesky(n, cov, lower) != FactorResult::kIndefinite) return true;
  double max_diag = 0;
  for (int i = 0; i < n; ++i) max_diag = std::fmax(max_diag, std::fabs(cov[i * n + i]));
  if (!std::isfinite(max_diag)) return false;
  const double base = max_diag > 0 ? max_diag : 1e-300;
  double added = 0;
  if (counts) ++counts->covariance_repairs;
  for (double relative = 1e-12; relative <= 1e-4 * 1.0000001; relative *= 10) {
    const double target = relative * base;
    for (int i = 0; i < n; ++i) cov[i * n + i] += target - added;
    added = target;
    if (counts) ++counts->jitter_escalations;
    if (psd_cholesky(n, cov, lower) != FactorResult::kIndefinite) return true;
  }
  return false;
}

void merge_gaussians(int n, int count, const double* weights, const double* means,
                     const double* covs, double* mean, double* cov) {
  double total = 0;
  for (int k = 0; k < count; ++k) total += weights[k];
  for (int i = 0; i < n; ++i) mean[i] = 0;
  for (int k = 0; k < count; ++k) {
    const double w = weights[k] / total;
    for (int i = 0; i < n; ++i) mean[i] += w * means[k * n + i];
  }
  for (int i = 0; i < n * n; ++i) cov[i] = 0;
  for (int k = 0; k < count; ++k) {
    const double w = weights[k] / total;
    const double* m_k = means + k * n;
    const double* c_k = covs + size_t(k) * n * n;
    for (int j = 0; j < n; ++j) {
      const double dj = m_k[j] - mean[j];
      for (int i = j; i < n; ++i) {
        const double di = m_k[i] - mean[i];
        cov[j * n + i] += w * (c_k[j * n + i] + di * dj);
      }
    }
  }
  symmetrize_from_lower(n, cov);
}

}  // namespace hgp
