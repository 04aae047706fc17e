// expected_cost.cpp - the closed forms of expected_cost.hpp.
#include "expected_cost.hpp"

#include <cmath>
#include <utility>

namespace hgp {
namespace {

// g(scale W) = E exp(-scale (x - x*)' W (x - x*) / 2) by an LU factorisation of
// B = I + scale S W with partial pivoting (B is not symmetric; its eigenvalues are >= 1).
// b (n x n) and y (n) are scratch; r = mean - target.
bool gaussian_exp_moment(int n, const double* r, const double* cov, const double* weight,
                         double scale, double* b, double* y, double* out) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double sum = 0;
      for (int k = 0; k < n; ++k) sum += cov[i * n + k] * weight[k * n + j];
      b[i * n + j] = (i == j ? 1.0 : 0.0) + scale * sum;
    }
  for (int i = 0; i < n; ++i) y[i] = r[i];
  double log_det = 0;
  for (int c = 0; c < n; ++c) {
    int pivot = c;
    for (int i = c + 1; i < n; ++i)
      if (std::fabs(b[i * n + c]) > std::fabs(b[pivot * n + c])) pivot = i;
    if (!(std::fabs(b[pivot * n + c]) > 0)) return false;
    if (pivot != c) {
      for (int j = 0; j < n; ++j) std::swap(b[c * n + j], b[pivot * n + j]);
      std::swap(y[c], y[pivot]);
    }
    const double p = b[c * n + c];
    log_det += std::log(std::fabs(p));
    for (int i = c + 1; i < n; ++i) {
      const double f = b[i * n + c] / p;
      if (f == 0) continue;
      for (int j = c; j < n; ++j) b[i * n + j] -= f * b[c * n + j];
      y[i] -= f * y[c];
    }
  }
  for (int i = n - 1; i >= 0; --i) {  // y = B^-1 r
    double sum = y[i];
    for (int j = i + 1; j < n; ++j) sum -= b[i * n + j] * y[j];
    y[i] = sum / b[i * n + i];
  }
  double quad = 0;  // r' (scale W) B^-1 r
  for (int i = 0; i < n; ++i) {
    double wy = 0;
    for (int j = 0; j < n; ++j) wy += weight[i * n + j] * y[j];
    quad += r[i] * scale * wy;
  }
  *out = std::exp(-0.5 * log_det - 0.5 * quad);
  return std::isfinite(*out);
}

}  // namespace

void quadratic_cost_moments(int d, const double* mean, const double* cov, const double* target,
                            const double* weight, double* scratch, double* first, double* second) {
  double* ms = scratch;          // M S (d x d)
  double* r = scratch + d * d;   // mean - target
  double* mr = r + d;            // M r
  for (int i = 0; i < d; ++i) r[i] = mean[i] - target[i];
  // M S row by row as a sum of rows of S, skipping M's zeros (a planner's weight is often
  // diagonal or block-diagonal: Q and R in one matrix); S is finite, so a skipped term
  // would have added a zero. Every entry still sums in ascending k.
  for (int i = 0; i < d; ++i) {
    const double* m_row = weight + size_t(i) * d;
    double* ms_row = ms + size_t(i) * d;
    double sum = 0;
    for (int j = 0; j < d; ++j) ms_row[j] = 0;
    for (int k = 0; k < d; ++k) {
      const double m = m_row[k];
      if (m == 0) continue;
      sum += m * r[k];
      const double* s_row = cov + size_t(k) * d;
      for (int j = 0; j < d; ++j) ms_row[j] += m * s_row[j];
    }
    mr[i] = sum;
  }
  double trace = 0, trace_sq = 0, rmr = 0, msm = 0;
  for (int i = 0; i < d; ++i) {
    trace += ms[i * d + i];
    double s_mr = 0;  // (S M r)_i
    for (int j = 0; j < d; ++j) {
      trace_sq += ms[i * d + j] * ms[j * d + i];
      s_mr += cov[i * d + j] * mr[j];
    }
    msm += mr[i] * s_mr;  // r' M S M r
    rmr += r[i] * mr[i];
  }
  const double mean_cost = trace + rmr;
  const double var_cost = 2 * trace_sq + 4 * msm;
  *first = mean_cost;
  *second = var_cost + mean_cost * mean_cost;
}

bool saturating_cost_moments(int n, const double* mean, const double* cov, const double* target,
                             const double* weight, double* scratch, double* first, double* second) {
  double* b = scratch;
  double* r = scratch + n * n;
  double* y = r + n;
  for (int i = 0; i < n; ++i) r[i] = mean[i] - target[i];
  double g1 = 0, g2 = 0;
  if (!gaussian_exp_moment(n, r, cov, weight, 1.0, b, y, &g1)) return false;
  if (!gaussian_exp_moment(n, r, cov, weight, 2.0, b, y, &g2)) return false;
  *first = 1 - g1;
  *second = 1 - 2 * g1 + g2;
  return true;
}

}  // namespace hgp
