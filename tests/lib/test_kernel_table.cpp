// Tests of the instruction-set dispatch (kernel_table.hpp): the active path is the widest
// the CPU runs (or HGP_ISA's), every path the CPU runs predicts the GP bit for bit like
// the others and within 1e-12 of the direct equations, and hgp_build_info names the path.
// (The guard's paths are checked against libsvm in test_guard_fast_path.cpp.)
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "gp_predict.hpp"
#include "gp_reference.hpp"
#include "hgp/hgp.h"
#include "kernel_table.hpp"
#include "test_support.hpp"

TEST_CASE("the active kernel path is the widest the CPU runs unless HGP_ISA asks for another",
          "[lib][kernels]") {
  const std::vector<const hgp::KernelTable*> paths = hgp_test::kernel_paths();
  REQUIRE(!paths.empty());
  const char* wanted = std::getenv("HGP_ISA");
  if (!wanted || !*wanted) {
    CHECK(&hgp::active_kernels() == paths.back());
  } else {
    bool runs = false;
    for (const hgp::KernelTable* p : paths) runs |= std::strcmp(p->path, wanted) == 0;
    if (runs) CHECK(std::string(hgp::active_kernels().path) == wanted);
  }
  const std::string info = hgp_build_info();
  CHECK(info.find(std::string("kernels=") + hgp::active_kernels().path) != std::string::npos);
#if defined(__x86_64__)
  CHECK(hgp::kernels_for(hgp::KernelPath::kSse2) != nullptr);  // every x86-64 CPU
#endif
}

TEST_CASE("every kernel path predicts the GP bit for bit alike and as the direct equations",
          "[lib][kernels][gp]") {
  // The arm's shape: 21 inputs, 14 outputs with their own lengthscales and inducing
  // points, 43 sigma points (padding in every width), m = 37 (remainders in the blocking).
  const int n_in = 21, n_out = 14, m = 37, points = 43;
  const hgp::GpSpec g = hgp_test::random_gp_spec(n_in, n_out, m, 91);
  std::mt19937_64 rng(92);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const hgp::GpView view = hgp_test::gp_view(g);
  std::vector<double> q(size_t(n_in) * points);
  for (double& v : q) v = u(rng);
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(n_in, m, points));
  hgp::ScratchArena scratch(memory.data, memory.size);

  std::vector<double> first_mean, first_var;
  for (const hgp::KernelTable* path : hgp_test::kernel_paths()) {
    INFO("kernel path " << path->path);
    std::vector<double> mean(n_out * points), var(n_out * points);
    REQUIRE(hgp::gp_predict_on(*path, view, q.data(), points, true, mean.data(), var.data(), scratch));
    double worst_mean = 0, worst_var = 0;
    for (int p = 0; p < points; ++p)
      for (int d = 0; d < n_out; ++d) {
        double dm, dv;
        hgp_test::direct_gp_predict(view, q.data() + p * n_in, d, &dm, &dv);
        worst_mean = std::fmax(worst_mean, std::fabs(mean[p * n_out + d] - dm) / (1 + std::fabs(dm)));
        worst_var = std::fmax(worst_var, std::fabs(var[p * n_out + d] - g.noise_var[d] - dv) / g.signal_var[d]);
      }
    CHECK(worst_mean < 1e-12);
    CHECK(worst_var < 1e-12);
    if (first_mean.empty()) {
      first_mean = mean;
      first_var = var;
    } else {
      CHECK(mean == first_mean);  // no FMA, the same order in every lane: the same bits
      CHECK(var == first_var);
    }
  }
}
