#include "request_values.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hgp/ut_params.h"
#include "wire.hpp"

namespace hgpd {
bool copy_finite(const uint8_t* source, size_t count, double* out, size_t* bad_index) {
  for (size_t i = 0; i < count; ++i) {
    const double v = load_be_double(source + 8 * i);
    if (!(std::fabs(v) <= kMaxMagnitude)) {  // also false for NaN
      *bad_index = i;
      return false;
    }
    out[i] = v;
  }
  return true;
}

RequestValues::RequestValues(const RequestLimits& limits) {
  const size_t n_x = size_t(limits.n_x), n_u = size_t(limits.n_u);
  const size_t steps = size_t(max_policy_steps(limits));
  x0_mean_.resize(n_x);
  x0_cov_.resize(n_x * n_x);
  K_.resize(std::max<size_t>(1, steps * n_u * n_x));
  k_.resize(std::max<size_t>(1, steps * n_u));
  S_.resize(std::max<size_t>(1, steps * n_u * n_u));
  u_min_.resize(std::max<size_t>(1, n_u));
  u_max_.resize(std::max<size_t>(1, n_u));
  const size_t n = std::max(n_x, n_u);
  cholesky_scratch_.resize(std::max<size_t>(1, n * n));
}

// Symmetric (to 1e-9 relative) and PSD: a Cholesky factorisation of A + eps I with a
// tiny eps succeeds, so exactly singular matrices (a zero policy noise) pass and
// indefinite ones do not.
bool check_symmetric_psd(const double* a, int n, const char* name, int step, double* l,
                         Validation* result) {
  double max_diag = 0;
  for (int i = 0; i < n; ++i) max_diag = std::max(max_diag, a[i * n + i]);
  for (int i = 0; i < n; ++i) {
    if (a[i * n + i] < 0)
      return reject(result, RejectReason::kNotPsd, "%s[%d] has a negative diagonal entry",
                    name, step);
    for (int j = 0; j < i; ++j) {
      const double scale = std::sqrt(a[i * n + i] * a[j * n + j]) + 1e-300;
      if (std::fabs(a[i * n + j] - a[j * n + i]) > 1e-9 * scale)
        return reject(result, RejectReason::kNotPsd, "%s[%d] is not symmetric", name, step);
    }
  }
  const double eps = 1e-12 * max_diag + 1e-300;
  for (int j = 0; j < n; ++j) {
    double d = a[j * n + j] + eps;
    for (int p = 0; p < j; ++p) d -= l[j * n + p] * l[j * n + p];
    if (!(d > 0))
      return reject(result, RejectReason::kNotPsd, "%s[%d] is not positive semi-definite", name,
                    step);
    const double root = std::sqrt(d);
    l[j * n + j] = root;
    for (int i = j + 1; i < n; ++i) {
      double s = a[i * n + j];
      for (int p = 0; p < j; ++p) s -= l[i * n + p] * l[j * n + p];
      l[i * n + j] = s / root;
    }
  }
  return true;
}

bool check_shared_values(const RequestView& v, const double* x0_cov, const double* S,
                         const double* u_min, const double* u_max, double* scratch,
                         Validation* result) {
  const size_t n_u = size_t(v.n_u);
  const struct {
    const char* name;
    double value;
  } options[] = {{"ut_alpha", v.ut_alpha}, {"ut_beta", v.ut_beta}, {"ut_kappa", v.ut_kappa}};
  for (const auto& o : options)
    if (!(std::fabs(o.value) <= kMaxMagnitude))
      return reject(result, RejectReason::kNonFinite, "%s is NaN, Inf or beyond 1e100", o.name);
  const hgp_ut_params ut = {v.ut_alpha, v.ut_beta, v.ut_kappa};
  char ut_problem[160];
  if (hgp_ut_params_check(v.n_x + v.n_u, &ut, ut_problem, sizeof(ut_problem)) != HGP_OK)
    return reject(result, RejectReason::kBadValue, "%s", ut_problem);

  if (!check_symmetric_psd(x0_cov, v.n_x, "x0_cov", 0, scratch, result)) return false;
  for (int t = 0; t < v.policy_steps; ++t)
    if (!check_symmetric_psd(S + size_t(t) * n_u * n_u, v.n_u, "policy S", t, scratch, result))
      return false;
  for (int i = 0; i < v.n_u_bounds; ++i)
    if (u_min[i] > u_max[i])
      return reject(result, RejectReason::kBadValue, "u_min[%d] > u_max[%d]", i, i);
  return true;
}

bool RequestValues::decode(const uint8_t* data, const RequestView& v,
                           hgp_rollout_request* request, Validation* result) {
  const size_t n_x = size_t(v.n_x), n_u = size_t(v.n_u), steps = size_t(v.policy_steps);
  struct Array {
    const char* name;
    size_t offset;
    size_t count;
    double* out;
  } arrays[] = {
      {"x0_mean", v.x0_mean_offset, n_x, x0_mean_.data()},
      {"x0_cov", v.x0_cov_offset, n_x * n_x, x0_cov_.data()},
      {"policy K", v.K_offset, steps * n_u * n_x, K_.data()},
      {"policy k", v.k_offset, steps * n_u, k_.data()},
      {"policy S", v.S_offset, steps * n_u * n_u, S_.data()},
      {"u_min", v.u_min_offset, size_t(v.n_u_bounds), u_min_.data()},
      {"u_max", v.u_max_offset, size_t(v.n_u_bounds), u_max_.data()},
  };
  for (const Array& a : arrays) {
    size_t bad = 0;
    if (!copy_finite(data + a.offset, a.count, a.out, &bad))
      return reject(result, RejectReason::kNonFinite, "%s[%zu] is NaN, Inf or beyond 1e100",
                    a.name, bad);
  }
  if (!check_shared_values(v, x0_cov_.data(), S_.data(), u_min_.data(), u_max_.data(),
                           cholesky_scratch_.data(), result))
    return false;

  hgp_rollout_request_init(request);
  request->horizon = v.horizon;
  request->x0_mean = x0_mean_.data();
  request->x0_cov = x0_cov_.data();
  request->initial_mode = v.initial_mode;
  request->policy.n_steps = v.policy_steps;
  request->policy.K = K_.data();
  request->policy.k = k_.data();
  request->policy.S = S_.data();
  request->policy.u_min = v.n_u_bounds ? u_min_.data() : nullptr;
  request->policy.u_max = v.n_u_bounds ? u_max_.data() : nullptr;
  request->mc_samples = v.mc_samples;
  request->max_segments = v.max_components;
  request->seed = uint64_t(v.seed);
  request->ut.alpha = v.ut_alpha;
  request->ut.beta = v.ut_beta;
  request->ut.kappa = v.ut_kappa;
  return true;
}

}  // namespace hgpd
