// synthetic_model.hpp - random but well-formed hybrid models of a chosen size, for the
// no-allocation test and the benchmark (tests/bench). GPs are built by build_gp_spec
// (FITC) from random smooth data; the guard is a nearest-cluster-like RBF SVM with
// libsvm's one-vs-one coefficient signs; transitions i -> i+1 and i -> i+2 (mod n_modes).
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "gp_builder.hpp"
#include "model_spec.hpp"

namespace hgp_test {

struct SyntheticSizes {
  int n_x = 14, n_u = 7, n_modes = 8, n_transitions = 12, n_inducing = 64, n_sv = 400;
};

// A model small enough for tests that run many rollouts: 6 states, 3 inputs, 4 modes.
inline SyntheticSizes small_synthetic_sizes() {
  SyntheticSizes s;
  s.n_x = 6;
  s.n_u = 3;
  s.n_modes = 4;
  s.n_transitions = 6;
  s.n_inducing = 24;
  s.n_sv = 60;
  return s;
}

// A GP from (x,u) -> x (reset) or dx (mode) trained on 2 m random points.
inline hgp::GpSpec synthetic_gp(const SyntheticSizes& s, bool reset, std::mt19937_64& rng) {
  const int d = s.n_x + s.n_u, n = 2 * s.n_inducing;
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> x(size_t(d) * n), y(size_t(n) * s.n_x);
  std::vector<double> a(size_t(s.n_x) * d);
  for (double& v : a) v = normal(rng) / std::sqrt(double(d));
  const double jump = reset ? normal(rng) : 0.0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < d; ++i) x[size_t(j) * d + i] = 0.5 * normal(rng);
    for (int o = 0; o < s.n_x; ++o) {
      double v = 0;
      for (int i = 0; i < d; ++i) v += a[size_t(o) * d + i] * x[size_t(j) * d + i];
      const double target = reset ? x[size_t(j) * d + o] + jump + 0.1 * std::tanh(v)
                                  : 0.02 * std::tanh(v) - 0.01 * x[size_t(j) * d + o];
      y[size_t(o) * n + j] = target + 1e-3 * normal(rng);
    }
  }
  hgp::GpBuildInput in;
  in.n_in = d;
  in.n_out = s.n_x;
  in.n_train = n;
  in.inputs = x.data();
  in.targets = y.data();
  in.output_mean.assign(s.n_x, 0.0);
  in.n_inducing = s.n_inducing;
  in.method = hgp::SparseMethod::kFitc;
  for (int o = 0; o < s.n_x; ++o) {
    hgp::GpHyper h;
    h.lengthscale.assign(d, 1.5 * std::sqrt(double(d)) / 3);
    h.signal_var = reset ? 1.0 : 1e-3;
    h.noise_var = reset ? 1e-4 : 1e-6;
    in.hyper.push_back(h);
    in.inducing.emplace_back(x.begin(), x.begin() + size_t(d) * s.n_inducing);
  }
  hgp::GpSpec spec;
  std::string error;
  hgp::build_gp_spec(in, &spec, &error);
  return spec;
}

inline hgp::SvmSpec synthetic_guard(const SyntheticSizes& s, std::mt19937_64& rng) {
  const int d = s.n_x + s.n_u, n_class = s.n_modes;
  std::normal_distribution<double> normal(0, 1);
  hgp::SvmSpec g;
  g.n_in = d;
  g.n_sv = s.n_sv;
  g.n_class = n_class;
  g.gamma = 0.5 / d;
  g.input_mean.assign(d, 0.0);
  g.input_std.assign(d, 0.3);
  std::vector<std::vector<double>> centre(n_class, std::vector<double>(d));
  for (auto& c : centre)
    for (double& v : c) v = 0.6 * normal(rng);
  g.support_vectors.assign(size_t(s.n_sv) * d, 0.0);
  g.sv_coef.assign(size_t(s.n_sv) * (n_class - 1), 0.0);
  int sv = 0;
  for (int c = 0; c < n_class; ++c) {
    g.labels.push_back(c);
    const int count = s.n_sv / n_class + (c < s.n_sv % n_class ? 1 : 0);
    g.n_sv_per_class.push_back(count);
    for (int k = 0; k < count; ++k, ++sv) {
      for (int i = 0; i < d; ++i)
        g.support_vectors[size_t(i) * s.n_sv + sv] = centre[c][i] + 0.7 * normal(rng);
      for (int slot = 0; slot < n_class - 1; ++slot) {
        const int other = slot < c ? slot : slot + 1;
        const double magnitude = 0.5 + 0.5 * std::fabs(normal(rng));
        g.sv_coef[size_t(slot) * s.n_sv + sv] = c < other ? magnitude : -magnitude;
      }
    }
  }
  for (int p = 0; p < n_class * (n_class - 1) / 2; ++p) g.rho.push_back(0.05 * normal(rng));
  return g;
}

inline hgp::ModelSpec synthetic_model(const SyntheticSizes& s, uint64_t seed) {
  std::mt19937_64 rng(seed);
  hgp::ModelSpec m;
  m.n_x = s.n_x;
  m.n_u = s.n_u;
  m.name = "synthetic";
  m.provenance = "tests/lib/synthetic_model.hpp";
  for (int i = 0; i < s.n_modes; ++i) {
    m.mode_gp.push_back(synthetic_gp(s, false, rng));
    m.mode_points.push_back(2 * s.n_inducing);
    m.initial_mode_prob.push_back(1.0 / s.n_modes);
  }
  for (int t = 0; t < s.n_transitions; ++t) {
    hgp::TransitionSpec tr;
    tr.from = t % s.n_modes;
    tr.to = (tr.from + 1 + t / s.n_modes) % s.n_modes;
    tr.count = 10;
    tr.reset = synthetic_gp(s, true, rng);
    m.transitions.push_back(tr);
  }
  m.guard = synthetic_guard(s, rng);
  return m;
}

}  // namespace hgp_test
