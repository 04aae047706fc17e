// hgp-bench samples - the rollout's guard-sample inputs at the arm's size: standard
// normals (Rng::normals, one call per segment step: 105 antithetic pairs x 21) and the
// samples of (x, u) drawn from them.
// Each figure is the fastest of many short repetitions: on a shared core the minimum
// is the cost of the code, the median says how noisy the machine was.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench_timing.hpp"
#include "policy.hpp"
#include "policy_samples_reference.hpp"
#include "sampler.hpp"

namespace hgp_bench {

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

  // A clipped policy of the arm's size with random gains and factors.
  hgp::Rng rng(2, 0);
  const size_t nx = size_t(n_x), nu = size_t(n_u);
  std::vector<double> gain(nu * nx), offset(nu), noise(nu * nu, 0.0);
  std::vector<double> x_mean(nx), x_factor(nx * nx, 0.0), noise_factor(nu * nu, 0.0);
  std::vector<double> u_min(nu, -0.5), u_max(nu, 0.5);
  rng.normals(gain.data(), gain.size());
  rng.normals(offset.data(), offset.size());
  rng.normals(x_mean.data(), x_mean.size());
  for (int c = 0; c < n_x; ++c)
    for (int r = c; r < n_x; ++r) x_factor[size_t(c) * n_x + r] = 0.1 * rng.uniform_open();
  for (int c = 0; c < n_u; ++c)
    for (int r = c; r < n_u; ++r) noise_factor[size_t(c) * n_u + r] = 0.1 * rng.uniform_open();
  const hgp_policy policy{1, gain.data(), offset.data(), noise.data(), u_min.data(), u_max.data()};
  const hgp::PolicyStep step = hgp::policy_step(policy, n_x, n_u, 0);
  std::vector<double> reference(size_t(n_samples) * d), samples(size_t(n_samples) * d);
  const Timing loop_time = time_repetitions(repetitions, [&] {
    hgp_test::reference_policy_samples(step, x_mean.data(), x_factor.data(), noise_factor.data(), normals.data(),
                                       n_samples, reference.data());
  });
  const Timing draw_time = time_repetitions(repetitions, [&] {
    hgp::draw_policy_samples(step, x_mean.data(), x_factor.data(), noise_factor.data(), normals.data(), n_samples,
                             samples.data());
  });
  const bool same = std::memcmp(reference.data(), samples.data(), samples.size() * sizeof(double)) == 0;
  std::printf("samples of (x, u), clipped policy: rollout's loop fastest %.1f ns per sample (median %.1f),\n"
              "  draw_policy_samples fastest %.1f ns per sample (median %.1f), %.2fx; bitwise equal: %s\n",
              loop_time.fastest / n_samples * 1e9, loop_time.median / n_samples * 1e9,
              draw_time.fastest / n_samples * 1e9, draw_time.median / n_samples * 1e9,
              loop_time.fastest / draw_time.fastest, same ? "yes" : "NO");
  return same ? 0 : 1;
}

}  // namespace hgp_bench
