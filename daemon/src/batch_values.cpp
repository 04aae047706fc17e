#include "batch_values.hpp"

#include <algorithm>

#include "request_values.hpp"

namespace hgpd {
BatchValues::BatchValues(const RequestLimits& limits) {
  const size_t n_x = size_t(limits.n_x), n_u = size_t(limits.n_u);
  const size_t steps = size_t(max_policy_steps(limits)), candidates = size_t(kMaxCandidates);
  const size_t targets = size_t(limits.max_horizon) + 1;
  // No more doubles than a batch request of kMaxBatchRequestBytes can carry.
  const size_t most = kMaxBatchRequestBytes / 8;
  x0_mean_.resize(n_x);
  x0_cov_.resize(n_x * n_x);
  K_.resize(std::max<size_t>(1, std::min(most, candidates * steps * n_u * n_x)));
  k_.resize(std::max<size_t>(1, std::min(most, candidates * steps * n_u)));
  S_.resize(std::max<size_t>(1, steps * n_u * n_u));
  u_min_.resize(std::max<size_t>(1, n_u));
  u_max_.resize(std::max<size_t>(1, n_u));
  x_target_.resize(std::max<size_t>(1, targets * n_x));
  x_weight_.resize(std::max<size_t>(1, n_x * n_x));
  u_target_.resize(std::max<size_t>(1, targets * n_u));
  u_weight_.resize(std::max<size_t>(1, n_u * n_u));
  const size_t n = std::max(n_x, n_u);
  scratch_.resize(std::max<size_t>(1, n * n));
  policies_.resize(candidates);
}

hgp_policy BatchValues::candidate(int c, double* gains) const {
  hgp_policy p = policies_[size_t(c)];
  if (gain_steps_ == policy_steps_) return p;
  const size_t block = size_t(n_u_) * size_t(n_x_);
  const double* gain = K_.data() + size_t(c) * block;
  for (size_t t = 0; t < size_t(policy_steps_); ++t) std::copy(gain, gain + block, gains + t * block);
  p.K = gains;
  return p;
}

bool BatchValues::decode(const uint8_t* data, const RequestView& v, hgp_batch_request* request,
                         Validation* result) {
  const size_t n_x = size_t(v.n_x), n_u = size_t(v.n_u), steps = size_t(v.policy_steps);
  const size_t candidates = size_t(v.n_candidates), targets = size_t(v.n_targets);
  const bool cost = v.reply_mode == kReplyCost;
  struct Array {
    const char* name;
    size_t offset;
    size_t count;
    std::vector<double>* out;
  } arrays[] = {
      {"x0_mean", v.x0_mean_offset, n_x, &x0_mean_},
      {"x0_cov", v.x0_cov_offset, n_x * n_x, &x0_cov_},
      {"policy K", v.K_offset, candidates * size_t(v.gain_steps) * n_u * n_x, &K_},
      {"policy k", v.k_offset, candidates * steps * n_u, &k_},
      {"policy S", v.S_offset, steps * n_u * n_u, &S_},
      {"u_min", v.u_min_offset, size_t(v.n_u_bounds), &u_min_},
      {"u_max", v.u_max_offset, size_t(v.n_u_bounds), &u_max_},
      {"x_target", v.x_target_offset, targets * n_x, &x_target_},
      {"x_weight", v.x_weight_offset, n_x * n_x, &x_weight_},
      {"u_target", v.u_target_offset, targets * size_t(v.n_u_target), &u_target_},
      {"u_weight", v.u_weight_offset, size_t(v.n_u_weight) * size_t(v.n_u_weight), &u_weight_},
  };
  for (const Array& a : arrays) {
    if (a.count > a.out->size())  // the validator's bounds make this unreachable
      return reject(result, RejectReason::kCountOverLimit, "%s has %zu values, more than %zu", a.name,
                    a.count, a.out->size());
    size_t bad = 0;
    if (!copy_finite(data + a.offset, a.count, a.out->data(), &bad))
      return reject(result, RejectReason::kNonFinite, "%s[%zu] is NaN, Inf or beyond 1e100", a.name, bad);
  }
  double* scratch = scratch_.data();
  if (!check_shared_values(v, x0_cov_.data(), S_.data(), u_min_.data(), u_max_.data(), scratch, result))
    return false;
  if (cost && !check_symmetric_psd(x_weight_.data(), v.n_x, "x_weight", 0, scratch, result)) return false;
  if (cost && v.n_u_weight > 0 &&
      !check_symmetric_psd(u_weight_.data(), v.n_u_weight, "u_weight", 0, scratch, result))
    return false;

  hgp_batch_request& r = *request;
  r = hgp_batch_request();
  hgp_rollout_request_init(&r.base);
  r.base.horizon = v.horizon;
  r.base.x0_mean = x0_mean_.data();
  r.base.x0_cov = x0_cov_.data();
  r.base.initial_mode = v.initial_mode;
  r.base.mc_samples = v.mc_samples;
  r.base.max_segments = v.max_components;
  r.base.seed = uint64_t(v.seed);
  r.base.ut.alpha = v.ut_alpha;
  r.base.ut.beta = v.ut_beta;
  r.base.ut.kappa = v.ut_kappa;
  r.base.variance_at_centre = v.propagation;
  r.exact = v.exact ? 1 : 0;
  gain_steps_ = v.gain_steps;
  policy_steps_ = v.policy_steps;
  n_x_ = v.n_x;
  n_u_ = v.n_u;
  for (size_t c = 0; c < candidates; ++c) {
    hgp_policy& p = policies_[c];
    p.n_steps = v.policy_steps;
    p.K = K_.data() + c * size_t(v.gain_steps) * n_u * n_x;  // candidate() expands one gain
    p.k = k_.data() + c * steps * n_u;
    p.S = S_.data();
    p.u_min = v.n_u_bounds ? u_min_.data() : nullptr;
    p.u_max = v.n_u_bounds ? u_max_.data() : nullptr;
  }
  r.n_candidates = v.n_candidates;
  r.policies = v.gain_steps == v.policy_steps ? policies_.data() : nullptr;  // else candidate(c)
  if (cost) {
    cost_.kind = v.cost_kind;
    cost_.n_targets = v.n_targets;
    cost_.x_target = x_target_.data();
    cost_.x_weight = x_weight_.data();
    cost_.u_target = v.n_u_target ? u_target_.data() : nullptr;
    cost_.u_weight = v.n_u_weight ? u_weight_.data() : nullptr;
    r.cost = &cost_;
  }
  return true;
}

}  // namespace hgpd
