// hgp-bench samples - the rollout's guard-sample inputs at the arm's size: standard
// normals (Rng::normals, one call per segment step: 105 antithetic pairs x 21) and the
// samples of (x, u) drawn from them.
// Each figure is the fastest of many short repetitions: on a shared core the minimum
// is the cost of the code, the median says how noisy the machine was.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "sampler.hpp"

namespace hgp_bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double fastest = 0, median = 0;  // seconds per repetition
};

template <class Body>
Timing time_repetitions(int repetitions, Body body) {
  std::vector<double> t(static_cast<size_t>(repetitions));
  for (int w = 0; w < 10; ++w) body();  // warm-up
  for (double& seconds : t) {
    const auto start = Clock::now();
    body();
    seconds = std::chrono::duration<double>(Clock::now() - start).count();
  }
  std::sort(t.begin(), t.end());
  return Timing{t.front(), t[t.size() / 2]};
}

}  // namespace

int bench_samples(int argc, char** argv) {
  int repetitions = 3000;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc && std::atoi(argv[i + 1]) > 0) {
      repetitions = std::atoi(argv[++i]);
      continue;
    }
    std::fprintf(stderr, "hgp-bench samples: unknown option '%s' (--repeats N)\n", argv[i]);
    return 2;
  }
  const int n_x = 14, n_u = 7, d = n_x + n_u, n_samples = 210, pairs = (n_samples + 1) / 2;
  std::printf("samples: arm size (n_x %d, n_u %d), %d samples per segment step, %d repetitions\n", n_x, n_u,
              n_samples, repetitions);

  std::vector<double> normals(size_t(pairs) * d);
  uint64_t stream = 0;
  const Timing normal_time = time_repetitions(repetitions, [&] {
    hgp::Rng rng(1, stream++);
    rng.normals(normals.data(), normals.size());
  });
  std::printf("Rng + normals(%zu): fastest %.2f ns per normal, median %.2f\n", normals.size(),
              normal_time.fastest / normals.size() * 1e9, normal_time.median / normals.size() * 1e9);
  return 0;
}

}  // namespace hgp_bench
