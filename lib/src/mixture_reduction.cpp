// mixture_reduction.cpp - Runnalls' greedy reduction within groups, pair bounds cached.
#include "mixture_reduction.hpp"

#include <cmath>
#include <cstring>

#include "gaussian_merge.hpp"

namespace hgp {

double log_det_psd(int n, const double* cov, double* factor) {
  psd_cholesky(n, cov, factor);
  double max_diag = 0;
  for (int i = 0; i < n; ++i) max_diag = std::fmax(max_diag, cov[i * n + i]);
  const double floor = max_diag > 0 ? kPivotZeroTolerance * max_diag : 1e-300;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double pivot = factor[i * n + i] * factor[i * n + i];
    sum += std::log(pivot > floor ? pivot : floor);
  }
  return sum;
}

double runnalls_bound(int n, double w_i, const double* m_i, const double* P_i, double log_det_i,
                      double w_j, const double* m_j, const double* P_j, double log_det_j,
                      const PairScratch& s) {
  const size_t nn = size_t(n) * n;
  s.pair_weight[0] = w_i;
  s.pair_weight[1] = w_j;
  std::memcpy(s.pair_mean, m_i, sizeof(double) * n);
  std::memcpy(s.pair_mean + n, m_j, sizeof(double) * n);
  std::memcpy(s.pair_cov, P_i, sizeof(double) * nn);
  std::memcpy(s.pair_cov + nn, P_j, sizeof(double) * nn);
  merge_gaussians(n, 2, s.pair_weight, s.pair_mean, s.pair_cov, s.merged_mean, s.merged_cov);
  const double log_det_ij = log_det_psd(n, s.merged_cov, s.factor);
  return 0.5 * ((w_i + w_j) * log_det_ij - w_i * log_det_i - w_j * log_det_j);
}

namespace {

// Slot indices and the pair-cost entry of group g; costs are kept for slot a < slot b.
struct Group {
  const GroupedMixture& m;
  const ReductionScratch& s;
  int g;
  size_t slot(int k) const { return size_t(g) * m.stride + k; }
  double& cost(int a, int b) const { return s.pair_cost[(size_t(g) * m.stride + a) * m.stride + b]; }
  const double* mean(int k) const { return m.mean + slot(k) * m.n; }
  const double* cov(int k) const { return m.cov + slot(k) * m.n * m.n; }
  bool alive(int k) const { return m.weight[slot(k)] > 0; }
  double score(int a, int b) const {
    return runnalls_bound(m.n, m.weight[slot(a)], mean(a), cov(a), s.log_det[slot(a)], m.weight[slot(b)],
                          mean(b), cov(b), s.log_det[slot(b)], s.pair);
  }
};

}  // namespace

int reduce_mixture(const GroupedMixture& m, int budget, const ReductionScratch& s) {
  const int n = m.n;
  const size_t nn = size_t(n) * n;
  int components = 0;
  for (int g = 0; g < m.groups; ++g) components += m.count[g];
  if (components <= budget) return 0;
  for (int g = 0; g < m.groups; ++g) {
    const Group group{m, s, g};
    for (int k = 0; k < m.count[g]; ++k) s.log_det[group.slot(k)] = log_det_psd(n, group.cov(k), s.pair.factor);
    for (int a = 0; a < m.count[g]; ++a)
      for (int b = a + 1; b < m.count[g]; ++b) group.cost(a, b) = group.score(a, b);
  }
  int merges = 0;
  while (components > budget) {
    int best_g = -1, best_a = 0, best_b = 0;
    double best = 0;
    for (int g = 0; g < m.groups; ++g) {
      const Group group{m, s, g};
      for (int a = 0; a < m.count[g]; ++a) {
        if (!group.alive(a)) continue;
        for (int b = a + 1; b < m.count[g]; ++b)
          if (group.alive(b) && (best_g < 0 || group.cost(a, b) < best)) {
            best = group.cost(a, b);
            best_g = g;
            best_a = a;
            best_b = b;
          }
      }
    }
    if (best_g < 0) break;  // every group is down to one component
    const Group group{m, s, best_g};
    group.score(best_a, best_b);  // the moment-matched pair into scratch
    const size_t into = group.slot(best_a);
    m.weight[into] += m.weight[group.slot(best_b)];
    m.weight[group.slot(best_b)] = 0;
    std::memcpy(m.mean + into * n, s.pair.merged_mean, sizeof(double) * n);
    std::memcpy(m.cov + into * nn, s.pair.merged_cov, sizeof(double) * nn);
    s.log_det[into] = log_det_psd(n, group.cov(best_a), s.pair.factor);
    for (int k = 0; k < m.count[best_g]; ++k) {
      if (k == best_a || !group.alive(k)) continue;
      if (k < best_a)
        group.cost(k, best_a) = group.score(k, best_a);
      else
        group.cost(best_a, k) = group.score(best_a, k);
    }
    --components;
    ++merges;
  }
  for (int g = 0; g < m.groups; ++g) {
    const Group group{m, s, g};
    int kept = 0;
    for (int k = 0; k < m.count[g]; ++k) {
      if (!group.alive(k)) continue;
      if (kept != k) {
        const size_t to = group.slot(kept), from = group.slot(k);
        m.weight[to] = m.weight[from];
        std::memcpy(m.mean + to * n, m.mean + from * n, sizeof(double) * n);
        std::memcpy(m.cov + to * nn, m.cov + from * nn, sizeof(double) * nn);
      }
      ++kept;
    }
    m.count[g] = kept;
  }
  return merges;
}

}  // namespace hgp
