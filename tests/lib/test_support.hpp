// test_support.hpp - helpers shared by the runtime's numerics tests: views over spec
// vectors (for testing a piece without the file format), scratch memory, small
// hand-built models, and a rollout runner that owns its workspace and result.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "arena.hpp"
#include "hgp/clock.hpp"
#include "hgp/hgp.h"
#include "model_spec.hpp"
#include "kernel_table.hpp"
#include "model_view.hpp"

namespace hgp_test {

// 64-byte-aligned heap memory for scratch arenas and workspaces (allocated before any
// measured call).
struct AlignedBuffer {
  explicit AlignedBuffer(size_t bytes)
      : size(hgp::align_up(bytes ? bytes : 64)),
        data(static_cast<uint8_t*>(std::aligned_alloc(64, size))) {}
  ~AlignedBuffer() { std::free(data); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  size_t size;
  uint8_t* data;
};

// The instruction-set paths this CPU runs, narrowest first (tests run each).
inline std::vector<const hgp::KernelTable*> kernel_paths() {
  std::vector<const hgp::KernelTable*> paths;
  for (int p = 0; p < int(hgp::KernelPath::kCount); ++p)
    if (const hgp::KernelTable* table = hgp::kernels_for(hgp::KernelPath(p))) paths.push_back(table);
  return paths;
}

inline hgp::GpView gp_view(const hgp::GpSpec& g) {
  hgp::GpView v;
  v.n_in = g.n_in;
  v.n_out = g.n_out;
  v.n_inducing = g.n_inducing;
  v.output_mean = g.output_mean.data();
  v.lengthscale = g.lengthscale.data();
  v.signal_var = g.signal_var.data();
  v.noise_var = g.noise_var.data();
  v.inducing = g.inducing.data();
  v.weights = g.weights.data();
  v.chol_kuu = g.chol_kuu.data();
  v.chol_b = g.chol_b.data();
  return v;
}

// An SvmView over an SvmSpec, with the derived sv_start the loader would make.
struct SvmViewHolder {
  explicit SvmViewHolder(const hgp::SvmSpec& s) {
    int32_t total = 0;
    for (int32_t c : s.n_sv_per_class) {
      sv_start.push_back(total);
      total += c;
    }
    view.n_in = s.n_in;
    view.n_sv = s.n_sv;
    view.n_class = s.n_class;
    view.gamma = s.gamma;
    view.input_mean = s.input_mean.data();
    view.input_std = s.input_std.data();
    view.labels = s.labels.data();
    view.n_sv_per_class = s.n_sv_per_class.data();
    view.sv_start = sv_start.data();
    view.support_vectors = s.support_vectors.data();
    view.sv_coef = s.sv_coef.data();
    view.rho = s.rho.data();
  }
  hgp::SvmView view;
  std::vector<int32_t> sv_start;
};

// A GP whose mean is exactly `mean` and variance exactly signal_var + noise_var
// everywhere in the region of interest: one inducing point so far away that every
// kernel value underflows to 0.
inline hgp::GpSpec constant_gp(int n_in, const std::vector<double>& mean, double signal_var,
                               double noise_var) {
  hgp::GpSpec g;
  const int n_out = int(mean.size());
  g.n_in = n_in;
  g.n_out = n_out;
  g.n_inducing = 1;
  g.output_mean = mean;
  g.lengthscale.assign(size_t(n_in) * n_out, 1.0);
  g.signal_var.assign(n_out, signal_var);
  g.noise_var.assign(n_out, noise_var);
  g.inducing.assign(size_t(n_in) * n_out, 1e4);
  g.weights.assign(n_out, 0.0);
  g.chol_kuu.assign(n_out, std::sqrt(signal_var));
  g.chol_b.assign(n_out, 1.0);
  return g;
}

// Two-class RBF guard whose decision K(s, A) - K(s, B) is positive exactly on A's side
// of the hyperplane bisecting the support vectors A and B (standardised space).
inline hgp::SvmSpec bisector_guard(const std::vector<double>& a, const std::vector<double>& b,
                                   int label_a, int label_b, double gamma) {
  hgp::SvmSpec s;
  const int n_in = int(a.size());
  s.n_in = n_in;
  s.n_sv = 2;
  s.n_class = 2;
  s.gamma = gamma;
  s.input_mean.assign(n_in, 0.0);
  s.input_std.assign(n_in, 1.0);
  s.labels = {label_a, label_b};
  s.n_sv_per_class = {1, 1};
  s.support_vectors.resize(size_t(2) * n_in);
  for (int i = 0; i < n_in; ++i) {
    s.support_vectors[size_t(i) * 2 + 0] = a[i];
    s.support_vectors[size_t(i) * 2 + 1] = b[i];
  }
  s.sv_coef = {1.0, -1.0};
  s.rho = {0.0};
  return s;
}

// A model loaded through write_model -> hgp_model_load_memory.
struct LoadedModel {
  explicit LoadedModel(const hgp::ModelSpec& spec) {
    std::vector<uint8_t> bytes;
    if (!hgp::write_model(spec, &bytes, &error)) return;
    char message[256] = {0};
    status = hgp_model_load_memory(bytes.data(), bytes.size(), &model, message, sizeof(message));
    if (status != HGP_OK) error = message;
  }
  ~LoadedModel() { hgp_model_free(model); }
  LoadedModel(const LoadedModel&) = delete;
  LoadedModel& operator=(const LoadedModel&) = delete;
  hgp_model* model = nullptr;
  hgp_status status = HGP_ERR_BAD_LAYOUT;
  std::string error;
};

// Mode 0: x' = x + 1 (+ var 1e-4); mode 1: x' = x - 0.2 (+ var 1e-4); transition 0 -> 1
// with reset x' = 10 (+ var 2e-3); guard: next mode 0 iff x < 0 (u does not matter).
inline hgp::ModelSpec two_mode_spec(std::vector<double> initial = {1.0, 0.0}) {
  hgp::ModelSpec m;
  m.n_x = 1;
  m.n_u = 1;
  m.name = "two-mode closed form";
  m.mode_gp = {hgp_test::constant_gp(2, {1.0}, 5e-5, 5e-5),
               hgp_test::constant_gp(2, {-0.2}, 4e-5, 6e-5)};
  m.mode_points = {10, 10};
  m.initial_mode_prob = initial;
  hgp::TransitionSpec t;
  t.from = 0;
  t.to = 1;
  t.count = 3;
  t.reset = hgp_test::constant_gp(2, {10.0}, 1e-3, 1e-3);
  m.transitions = {t};
  m.guard = hgp_test::bisector_guard({-1, 0}, {1, 0}, 0, 1, 0.01);
  return m;
}

// Workspace + result + policy arrays of one rollout configuration.
struct RolloutRunner {
  RolloutRunner(const hgp_model* m, hgp_limits lim) : model(m), limits(lim) {
    hgp_model_info info{};
    hgp_model_get_info(model, &info);
    n_x = info.n_x;
    n_u = info.n_u;
    create_status = hgp_workspace_new(model, &limits, &workspace);
    result_memory.resize(hgp_result_size(n_x, limits.max_horizon, limits.max_segments) / 8 + 1);
    hgp_result_bind(&result, n_x, limits.max_horizon, limits.max_segments, result_memory.data(),
                    result_memory.size() * 8);
    hgp_rollout_request_init(&request);
    request.horizon = limits.max_horizon;
    x0_mean.assign(n_x, 0.0);
    x0_cov.assign(size_t(n_x) * n_x, 0.0);
    K.assign(size_t(n_u) * n_x, 0.0);
    k.assign(n_u, 0.0);
    S.assign(size_t(n_u) * n_u, 0.0);
  }
  ~RolloutRunner() { hgp_workspace_free(workspace); }
  RolloutRunner(const RolloutRunner&) = delete;
  RolloutRunner& operator=(const RolloutRunner&) = delete;

  // Points the request at this runner's arrays (time-invariant policy) and runs.
  hgp_status run() {
    request.x0_mean = x0_mean.data();
    request.x0_cov = x0_cov.data();
    request.policy.n_steps = int32_t(K.size() / (size_t(n_u) * n_x));
    request.policy.K = K.data();
    request.policy.k = k.data();
    request.policy.S = S.data();
    return hgp_rollout(model, workspace, &request, &result, &stats);
  }

  int index(int t, int c) const { return t * result.capacity_segments + c; }
  double mean(int t, int c, int i) const { return result.mean[size_t(index(t, c)) * n_x + i]; }
  double cov(int t, int c, int i, int j) const {
    return result.cov[size_t(index(t, c)) * n_x * n_x + size_t(i) * n_x + j];
  }
  double weight(int t, int c) const { return result.weight[index(t, c)]; }
  int mode(int t, int c) const { return result.mode[index(t, c)]; }
  size_t result_bytes() const { return hgp_result_size(n_x, limits.max_horizon, limits.max_segments); }

  const hgp_model* model;
  hgp_limits limits;
  int n_x = 0, n_u = 0;
  hgp_status create_status = HGP_ERR_NULL_ARGUMENT;
  hgp_workspace* workspace = nullptr;
  std::vector<double> result_memory;
  hgp_rollout_result result{};
  hgp_rollout_request request{};
  hgp_rollout_stats stats{};
  std::vector<double> x0_mean, x0_cov, K, k, S;
};

// p(x_0) with variance 0.05 per state, a stabilising gain -0.3 from state i to input i and
// action variance 1e-3, seed 5, the initial mode from the model's prior.
inline void use_stable_diagonal_policy(RolloutRunner& r) {
  for (int i = 0; i < r.n_x; ++i) r.x0_cov[size_t(i) * r.n_x + i] = 0.05;
  for (int i = 0; i < r.n_u && i < r.n_x; ++i) {
    r.K[size_t(i) * r.n_x + i] = -0.3;
    r.S[size_t(i) * r.n_u + i] = 1e-3;
  }
  r.request.seed = 5;
  r.request.initial_mode = -1;
}

}  // namespace hgp_test
