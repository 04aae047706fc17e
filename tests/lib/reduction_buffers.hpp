// reduction_buffers.hpp - the memory of a grouped mixture (`groups` groups of up to `stride`
// components of dimension n, mixture_reduction.hpp) and of its reduction's scratch, with the
// views reduce_mixture takes, for the tests and hgp-bench reduction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mixture_reduction.hpp"

namespace hgp_test {

struct ReductionBuffers {
  int n, groups, stride;
  // The mixture: group g's k-th component at slot g * stride + k, k < count[g].
  std::vector<double> weight, mean, cov;
  std::vector<int32_t> count;
  // The scratch.
  std::vector<double> pair_cost, log_det, pair_weight, pair_mean, pair_cov, merged_mean, merged_cov, factor;

  ReductionBuffers(int n_, int groups_, int stride_)
      : n(n_), groups(groups_), stride(stride_), weight(size_t(groups) * size_t(stride)),
        mean(weight.size() * size_t(n)), cov(weight.size() * size_t(n) * size_t(n)), count(size_t(groups), 0),
        pair_cost(weight.size() * size_t(stride)), log_det(weight.size()), pair_weight(2),
        pair_mean(2 * size_t(n)), pair_cov(2 * size_t(n) * size_t(n)), merged_mean(size_t(n)),
        merged_cov(size_t(n) * size_t(n)), factor(size_t(n) * size_t(n)) {}

  // Views of the vectors above (valid while none is resized).
  hgp::GroupedMixture mixture() {
    hgp::GroupedMixture m;
    m.n = n;
    m.groups = groups;
    m.stride = stride;
    m.weight = weight.data();
    m.mean = mean.data();
    m.cov = cov.data();
    m.count = count.data();
    return m;
  }
  hgp::PairScratch pair() {
    return hgp::PairScratch{pair_weight.data(), pair_mean.data(), pair_cov.data(),
                            merged_mean.data(), merged_cov.data(), factor.data()};
  }
  hgp::ReductionScratch scratch() {
    hgp::ReductionScratch s;
    s.pair_cost = pair_cost.data();
    s.log_det = log_det.data();
    s.pair = pair();
    return s;
  }
};

}  // namespace hgp_test
