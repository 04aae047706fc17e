// make_test_model.cpp - writes a small, real two-mode model (exact GPs trained on a
// known linear system, a guard on the sign of the position) for tests that need a model
// file: the C11 client test and the daemon's tests.
// usage: make_test_model OUT.hgpm
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "gp_builder.hpp"
#include "model_spec.hpp"

namespace {

// Exact GP on n random points of f(xu) (targets n x n_x column-major).
hgp::GpSpec fit(int n_x, int n_u, int n, double slope, double offset, std::mt19937_64& rng) {
  const int n_in = n_x + n_u;
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> inputs(size_t(n_in) * n), targets(size_t(n) * n_x);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < n_in; ++i) inputs[size_t(a) * n_in + i] = normal(rng);
    for (int d = 0; d < n_x; ++d) targets[size_t(d) * n + a] = slope * inputs[size_t(a) * n_in + d] + offset + 0.01 * normal(rng);
  }
  hgp::GpBuildInput in;
  in.n_in = n_in;
  in.n_out = n_x;
  in.n_train = n;
  in.inputs = inputs.data();
  in.targets = targets.data();
  in.output_mean.assign(size_t(n_x), offset);
  for (int d = 0; d < n_x; ++d) in.hyper.push_back({std::vector<double>(size_t(n_in), 2.0), 1.0, 1e-4});
  in.n_inducing = n;
  hgp::GpSpec spec;
  std::string error;
  if (!hgp::build_gp_spec(in, &spec, &error)) {
    std::fprintf(stderr, "make_test_model: %s\n", error.c_str());
    std::exit(1);
  }
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_test_model OUT.hgpm\n");
    return 2;
  }
  std::mt19937_64 rng(5);
  hgp::ModelSpec spec;
  spec.n_x = 2;
  spec.n_u = 1;
  spec.name = "two-mode-test";
  spec.provenance = "tests/c_api/make_test_model.cpp";
  spec.mode_gp = {fit(2, 1, 30, 0.05, 0.02, rng), fit(2, 1, 30, -0.1, 0.0, rng)};
  spec.mode_points = {30, 30};
  spec.initial_mode_prob = {1.0, 0.0};
  hgp::TransitionSpec t;
  t.from = 0;
  t.to = 1;
  t.count = 10;
  t.reset = fit(2, 1, 10, 0.5, 0.0, rng);
  spec.transitions = {t};
  // Guard: mode 1 when x0 > 0.3 (a linear boundary through the RBF: one SV per side).
  hgp::SvmSpec& g = spec.guard;
  g.n_in = 3;
  g.n_class = 2;
  g.n_sv = 2;
  g.gamma = 1.0;
  g.input_mean = {0, 0, 0};
  g.input_std = {1, 1, 1};
  g.labels = {0, 1};
  g.n_sv_per_class = {1, 1};
  g.support_vectors = {-0.7, 0, 0, 1.3, 0, 0};
  g.sv_coef = {1.0, -1.0};
  g.rho = {0.0};
  std::string error;
  if (!hgp::save_model(spec, argv[1], &error)) {
    std::fprintf(stderr, "make_test_model: %s\n", error.c_str());
    return 1;
  }
  return 0;
}
