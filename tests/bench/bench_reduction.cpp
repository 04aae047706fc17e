// hgp-bench reduction - the component budget's mixture reduction (mixture_reduction.hpp)
// alone, at the arm's state size: a step's arrivals, spread over modes, reduced to the
// budget by Runnalls' rule. That is the reduction's cost per rollout step; the rollout's
// own per-step time with the same budget comes from hgp-bench rollout --components B.
// Each figure is the fastest (and the median) of many repetitions, each starting from the
// same arrivals; the copy that restores them is timed on its own and subtracted.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <Eigen/Core>

#include "bench_timing.hpp"
#include "mixture_reduction.hpp"
#include "reduction_buffers.hpp"
#include "sampler.hpp"

namespace hgp_bench {

namespace {

bool parse_int(int argc, char** argv, int* i, const char* name, int low, int* value) {
  if (std::strcmp(argv[*i], name) != 0) return false;
  char* end = nullptr;
  const long v = *i + 1 < argc ? std::strtol(argv[*i + 1], &end, 10) : 0;
  if (*i + 1 >= argc || !end || *end || v < low || v > 1000000) {
    std::fprintf(stderr, "hgp-bench reduction: %s needs an integer >= %d\n", name, low);
    std::exit(2);
  }
  *value = int(v);
  ++*i;
  return true;
}

}  // namespace

int bench_reduction(int argc, char** argv) {
  int n = 14, modes = 4, arrivals = 16, budget = 8, repeats = 20000;
  for (int i = 2; i < argc; ++i) {
    if (parse_int(argc, argv, &i, "--n-x", 1, &n) || parse_int(argc, argv, &i, "--modes", 1, &modes) ||
        parse_int(argc, argv, &i, "--arrivals", 1, &arrivals) ||
        parse_int(argc, argv, &i, "--components", 1, &budget) || parse_int(argc, argv, &i, "--repeats", 1, &repeats))
      continue;
    std::fprintf(stderr, "hgp-bench reduction: unknown option '%s'\n", argv[i]);
    return 2;
  }
  if (budget < modes || arrivals < modes) {
    std::fprintf(stderr, "hgp-bench reduction: --components and --arrivals must be at least --modes\n");
    return 2;
  }
  // Arrivals dealt round-robin to the modes; random means (spread 1) and covariances.
  const int stride = (arrivals + modes - 1) / modes;
  const size_t slots = size_t(modes) * stride, nn = size_t(n) * n;
  hgp_test::ReductionBuffers buffers(n, modes, stride);
  std::vector<double>& weight = buffers.weight;
  std::vector<double>& mean = buffers.mean;
  std::vector<double>& cov = buffers.cov;
  std::vector<int32_t>& count = buffers.count;
  hgp::Rng rng(2020, 7);
  Eigen::MatrixXd a(n, n);
  for (int k = 0; k < arrivals; ++k) {
    const int g = k % modes;
    const size_t slot = size_t(g) * stride + count[g]++;
    weight[slot] = 0.02 + 0.01 * k;
    rng.normals(mean.data() + slot * n, n);
    rng.normals(a.data(), a.size());
    Eigen::Map<Eigen::MatrixXd>(cov.data() + slot * nn, n, n) =
        0.01 * (a * a.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n));
  }
  const std::vector<double> weight0 = weight, mean0 = mean, cov0 = cov;
  const std::vector<int32_t> count0 = count;
  const hgp::GroupedMixture mixture = buffers.mixture();
  const hgp::ReductionScratch scratch = buffers.scratch();
  auto restore = [&] {
    std::memcpy(weight.data(), weight0.data(), sizeof(double) * slots);
    std::memcpy(mean.data(), mean0.data(), sizeof(double) * slots * n);
    std::memcpy(cov.data(), cov0.data(), sizeof(double) * slots * nn);
    std::memcpy(count.data(), count0.data(), sizeof(int32_t) * modes);
  };
  int merges = 0;
  const Timing copy = time_repetitions(repeats, restore);
  const Timing both = time_repetitions(repeats, [&] {
    restore();
    merges = hgp::reduce_mixture(mixture, budget, scratch);
  });
  int pairs = 0;
  for (int g = 0; g < modes; ++g) pairs += count0[g] * (count0[g] - 1) / 2;
  std::printf("reduction: n_x %d, %d arrivals over %d modes reduced to %d components (%d merges, %d pairs "
              "scored first), %d repetitions\n",
              n, arrivals, modes, budget, merges, pairs, repeats);
  std::printf("per step: fastest %.2f us, median %.2f us (restoring the arrivals, subtracted: fastest %.2f us)\n",
              (both.fastest - copy.fastest) * 1e6, (both.median - copy.median) * 1e6, copy.fastest * 1e6);
  return 0;
}

}  // namespace hgp_bench
