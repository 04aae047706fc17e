// mixture_reduction.hpp - reducing a Gaussian mixture to a component budget (the rollout's
// hgp_rollout_request.component_budget): Runnalls' rule (A. R. Runnalls, "Kullback-Leibler
// approach to Gaussian mixture reduction", IEEE T-AES 2007). Merging components i and j
// by moment matching changes the mixture by a KL divergence of at most
//   B(i, j) = 0.5 [(w_i + w_j) log det P_ij - w_i log det P_i - w_j log det P_j],
// P_ij the moment-matched covariance; the pair with the smallest bound is merged first,
// greedily, until the budget is met. Merges stay within a group (the rollout's modes), so
// each group's total weight, mean and covariance are kept exactly.
//
// Matrices are column-major n x n (symmetric, so either order). Nothing allocates.
#pragma once

#include <cstdint>

namespace hgp {

// log det of the symmetric PSD matrix cov from its semidefinite Cholesky factor (factor:
// n x n scratch). A zero pivot counts at the factor's zero tolerance (kPivotZeroTolerance of
// the largest diagonal, or 1e-300 for a zero matrix): a finite, very negative log det, so
// merging into a singular component is expensive rather than undefined.
double log_det_psd(int n, const double* cov, double* factor);

// Scratch for the pair being scored or merged.
struct PairScratch {
  double* pair_weight = nullptr;  // 2
  double* pair_mean = nullptr;    // 2 n
  double* pair_cov = nullptr;     // 2 n n
  double* merged_mean = nullptr;  // n
  double* merged_cov = nullptr;   // n n
  double* factor = nullptr;       // n n
};

// B(i, j) of the components (w_i, m_i, P_i) and (w_j, m_j, P_j), log_det_i/j their log
// dets (log_det_psd); the moment-matched pair is left in scratch.merged_mean/merged_cov.
double runnalls_bound(int n, double w_i, const double* m_i, const double* P_i, double log_det_i,
                      double w_j, const double* m_j, const double* P_j, double log_det_j,
                      const PairScratch& scratch);

// A mixture whose components come in groups: group g's k-th component is at slot
// g * stride + k, k < count[g]. Weights > 0 (any scale: the rule is scale-invariant).
struct GroupedMixture {
  int n = 0, groups = 0, stride = 0;
  double* weight = nullptr;  // groups * stride
  double* mean = nullptr;    // groups * stride * n
  double* cov = nullptr;     // groups * stride * n * n
  int32_t* count = nullptr;  // groups
};

struct ReductionScratch {
  double* pair_cost = nullptr;  // groups * stride * stride: B of each pair of a group
  double* log_det = nullptr;    // groups * stride
  PairScratch pair;
};

// Merges, within groups, the pair with the smallest Runnalls bound (ties: the lowest group,
// then the lowest slots) until at most `budget` components are left or every group holds
// one. A merged pair takes the lower slot; the survivors keep their order, compacted to
// the front of their group. Returns the number of merges.
int reduce_mixture(const GroupedMixture& mixture, int budget, const ReductionScratch& scratch);

}  // namespace hgp
