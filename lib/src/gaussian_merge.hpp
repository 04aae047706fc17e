// gaussian_merge.hpp - Gaussian bookkeeping that keeps every covariance symmetric
// positive semi-definite (PSD) by construction: moment matching of weighted
// Gaussians, semidefinite Cholesky factors, and a counted jitter repair for the rare
// matrix that rounding (or a negative UT centre weight) pushed out of the PSD cone.
//
// All matrices are column-major and square (n x n); only dense small n (<= a few
// dozen) is intended. Nothing allocates.
#pragma once

#include <cstdint>

namespace hgp {

enum class FactorResult {
  kPositiveDefinite,  // every pivot clearly positive
  kSemidefinite,      // some pivots ~0 (relative to the largest diagonal): zero columns
  kIndefinite,        // a pivot clearly negative, or a NaN: not PSD
};

// Relative size (to the largest diagonal entry) below which a pivot counts as zero,
// and below whose negative a matrix counts as indefinite.
constexpr double kPivotZeroTolerance = 1e-12;
constexpr double kPivotNegativeTolerance = 1e-9;

// Lower Cholesky factor L (n x n, upper part set to 0) of the symmetric PSD matrix a
// (only its lower triangle is read), with L L^T = a up to rounding. Pivots within
// the tolerances of zero give zero columns, so rank-deficient covariances (a
// deterministic start, a noiseless policy) factor without jitter. a and lower may
// not alias.
FactorResult psd_cholesky(int n, const double* a, double* lower);

// Counts of covariance repairs (the hgp_rollout_stats fields of the same names).
struct PsdRepairCounts {
  int32_t covariance_repairs = 0;   // matrices found non-PSD and repaired
  int32_t jitter_escalations = 0;   // x10 jitter increases used by those repairs
};

// Factors cov; when it is not PSD, adds jitter * I to cov itself (so the stored
// covariance and its factor stay consistent, docs/DESIGN.md §4 lesson 3), starting at 1e-12
// of the largest diagonal (or 1e-300 absolute) and multiplying by 10 up to 1e-4
// relative. Symmetrises cov (lower triangle mirrored) first. Returns false when even
// the largest jitter fails (NaN input): the caller reports HGP_ERR_NUMERICAL.
bool factor_covariance(int n, double* cov, double* lower, PsdRepairCounts* counts);

// Copies the lower triangle of a onto its upper triangle.
void symmetrize_from_lower(int n, double* a);

// Moment matching: the single Gaussian with the mean and covariance of the mixture
// sum_k weights[k] N(means[:,k], covs[:,:,k]) / sum_k weights[k].
// means (n x count), covs (n x n x count), weights (count) >= 0 with a positive sum.
// cov = sum_k w_k (C_k + (m_k - m)(m_k - m)^T) / W is PSD when every C_k is.
void merge_gaussians(int n, int count, const double* weights, const double* means,
                     const double* covs, double* mean, double* cov);

}  // namespace hgp
