// rollout.cpp - Algorithm 2 of Khader et al. (probabilistic switching) in fixed
// memory: hgp_rollout, the request defaults, the result binding, and the single
// evaluations hgp_guard_predict / hgp_gp_predict.
//
// ---- Algorithm 2 as hgp implements it ------------------------------------------------
// The prediction of x_t is a mixture of weighted Gaussian segments, at most one per
// mode (with a component budget, several per mode: 4). Step 0 is p(x0): with
// initial_mode >= 0 (or -2, the guard's label at the initial mean and the first
// noiseless action) one segment of weight 1; with -1 one segment per mode with
// initial_mode_prob > 0, weighted by it (then capped as in 5).
// For each step t and each segment s (mode i, weight w, p(x) = N(mu, P)):
//  1. Joint p(x, u) with the step's policy u = clip(K x + k + e), e ~ N(0, S): exact
//     ([mu; K mu + k], [[P, P K^T]; [K P, K P K^T + S]]) when unclipped or when every
//     bound is more than 8 standard deviations of u away (the clip then acts with
//     probability < 1e-15); by a UT over (x, e) through the clip otherwise (policy.hpp).
//  2. Guard split. N = mc_samples draws of (x, e) from generator (seed, stream
//     t * n_modes + i + 2^32 r), r the segment's rank among those of mode i (0 with one
//     per mode), so every step/segment has its own reproducible stream; draws
//     come in antithetic pairs (z, -z), which cancels the odd-order error of the split
//     probabilities and means at no cost and stays exactly reproducible. Each draw is
//     mapped through the (clipped) policy to an exact sample of (x, u) and classified
//     by the guard linearised at the joint's mean where its certified bound decides,
//     else by the guard's fast path, else exactly (guard_linear.hpp, svm_guard.hpp: the
//     labels are libsvm's either way);
//     p(j) = n_j / N. The draws that went to j give p(x, u | s -> j):
//       - n_j == N (no split): the joint of step 1 itself, free of sampling noise;
//       - otherwise the sample mean m_j and a shrunk covariance
//           C_j = ((n_j - 1) S_j + nu C) / (n_j - 1 + nu),   nu = n_x + n_u,
//         S_j the unbiased sample covariance (0 for n_j = 1), C the joint's: the
//         posterior mean under an inverse-Wishart prior of nu pseudo-samples centred
//         on the parent. It is full rank whenever the parent is, even for n_j <= n_xu,
//         and tends to S_j as n_j grows.
//     A guard label j != i that is not an allowed transition (i, j), or not a mode at
//     all, is ruled "stays in mode i": those draws join mode i's split and their mass
//     w n_j / N is added to stats.mass_not_in_table.
//  3. Propagation of each split by the UT (2 n_xu + 1 sigma points):
//       j == i: x' = x + f_i(x, u) (mode GP mean);
//       j != i: x' = r_ij(x, u) (reset-map GP mean, the absolute next state), or with
//               request.ignore_reset_maps x' = x + f_j(x, u) (the ablation);
//     covariance = UT covariance of the means + diag(E_sigma[var(x, u)]), where var is
//     the GP's predictive variance INCLUDING the learned noise (docs/DESIGN.md §4 lesson 1) and
//     E_sigma its expectation over the sigma points with the mean weights: the law of
//     total variance, Var x' = E[Var(x'|x,u)] + Var E[x'|x,u], with both terms by the
//     same quadrature. (The authors added the variance at the centre point only; the
//     expectation costs the triangular solves at every point but is not overconfident
//     where the variance changes across the split. request.variance_at_centre = 1
//     selects the authors' choice: the solves at one point instead of 2 n_xu + 1,
//     about half the GP cost; BENCHMARKS.md has both figures. HGP_PROPAGATE_LINEARISED
//     takes the means and variance at the split's mean and the covariance through the
//     GP mean's Jacobian there instead of the sigma points: linearised_propagation.hpp.)
//  4. Everything arriving in the same mode is merged by moment matching; weights add,
//     w_{t+1}(j) = sum_s w_s p_s(j). With request.component_budget = B > 0 the arrivals
//     stay separate components instead, and while more than B are left the pair within
//     one mode with the smallest Runnalls bound on the KL divergence the merge causes is
//     moment-matched (mixture_reduction.hpp): the mode probabilities are the same as
//     with one per mode, only the shape within a mode is kept. Merging all of a mode's
//     arrivals pairwise gives the same moments as merging them at once.
//  5. Pruning and the hard cap. A split lighter than prune_weight (of the step's mass,
//     1) is not propagated unless it is its segment's heaviest; a mode whose arrivals
//     weigh less than prune_weight of everything that arrived is dropped unless it is
//     the heaviest. When more modes carry weight than max_segments (or than B), the
//     lowest weights are dropped (ties: the higher mode index goes first). The rest is
//     renormalised to sum 1 and the dropped fraction added to stats.mass_pruned.
// Every covariance is symmetric PSD by construction (sums of outer products with
// non-negative weights, convex combinations); the factorisation of each one checks it,
// and a matrix that rounding or a negative UT centre weight made indefinite gets
// diagonal jitter in place (counted in covariance_repairs / jitter_escalations).
// The request is validated before any work (HGP_ERR_BAD_REQUEST / HGP_ERR_OVER_LIMIT);
// the deadline (CLOCK_MONOTONIC) is checked after each step, and with
// request.pace_min_mc_samples a rollout falling behind it makes its remaining steps
// cheaper, one rung of the ladder at a time (pacing.hpp), rather than stopping short.
// Nothing allocates: all arrays are the workspace's (workspace.hpp), Eigen only maps them.
// -------------------------------------------------------------------------------------
#include <algorithm>
#include <cmath>
#include <cstring>

#include "expected_cost.hpp"
#include "gaussian_merge.hpp"
#include "gp_predict.hpp"
#include "guard_linear.hpp"
#include "hgp/hgp.h"
#include "linearised_propagation.hpp"
#include "mixture_reduction.hpp"
#include "model_internal.hpp"
#include "pacing.hpp"
#include "hgp/clock.hpp"
#include "policy.hpp"
#include "sampler.hpp"
#include "svm_guard.hpp"
#include "unscented.hpp"
#include "workspace.hpp"

namespace hgp {
namespace {

bool all_finite(const double* values, size_t count) {
  for (size_t i = 0; i < count; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

// Symmetric (relative 1e-9 of the largest entry) and PSD within the factor tolerances.
// `factor` is n x n scratch.
bool symmetric_psd(int n, const double* a, double* factor) {
  double largest = 0;
  for (int i = 0; i < n * n; ++i) largest = std::fmax(largest, std::fabs(a[i]));
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i)
      if (std::fabs(a[j * n + i] - a[i * n + j]) > 1e-9 * largest) return false;
  return psd_cholesky(n, a, factor) != FactorResult::kIndefinite;
}

struct Rollout {
  const ModelView& model;
  hgp_workspace& ws;
  WorkspaceArrays& a;
  const hgp_rollout_request& request;
  hgp_rollout_result* result;       // each output may be nullptr (not asked for)
  hgp_moments* moments;
  const hgp_cost* cost;             // with cost_out
  hgp_cost_summary* cost_out;
  bool cost_uses_joint = false;     // a quadratic cost with an action term
  double step_cost_first = 0, step_cost_second = 0;  // sum_s w_s E c, E c^2 of this step
  UtWeights ut;
  int n = 0, nu = 0, d = 0, n_points = 0, n_samples = 0, max_segments = 0;
  int component_budget = 0;  // 0: one Gaussian per mode
  int propagation = HGP_PROPAGATE_UNSCENTED;  // hgp_propagation: how a split goes through a GP
  int n_segments = 0;
  Pacer pacer;
  int64_t propagations = 0;  // a component through one GP: the unit of a step's work
  PsdRepairCounts repairs;
  double mass_pruned = 0, mass_not_in_table = 0, flops = 0;
  double prune_weight = 0;      // of the step's mass; 0: prune nothing
  double step_mass_dropped = 0; // splits of this step not propagated
  int segments_max = 0;
  int64_t segment_steps = 0;         // components summed over the steps run
  int64_t centre_segment_steps = 0;  // of which with the GP variance at the centre (or linearised)
  long guard_samples = 0, guard_exact_samples = 0;
  // The linearised guard's recent record (process_segment), the workspace's: it carries
  // over from one rollout to the next.
  int32_t& linear_misses = ws.guard_linear_misses;
  int32_t& linear_rest = ws.guard_linear_rest;
  int32_t& linear_rest_length = ws.guard_linear_rest_length;  // of the next rest; 0: the shortest

  Rollout(const ModelView& m, hgp_workspace& w, const hgp_rollout_request& r,
          hgp_rollout_result* res, hgp_moments* mom, const hgp_cost* c, hgp_cost_summary* co)
      : model(m), ws(w), a(w.arrays), request(r), result(res), moments(mom), cost(c), cost_out(co) {}

  hgp_status validate();
  hgp_status validate_cost();
  bool add_cost(int t, double w, const double* x_mean, const double* x_cov, const double* joint_mean,
                const double* joint_cov);
  hgp_status close_step_cost(int t);
  hgp_status final_step_cost(int t);
  hgp_status initial_segments();
  int initial_mode = -1;  // the request's, or the guard's with -2
  hgp_status step(int t);
  hgp_status process_segment(int t, const PolicyStep& policy, int s, int rank);
  hgp_status propagate_split(int from_mode, int to_mode, double weight, bool factored);
  int cap_modes(double* kept_total);
  void cap_and_merge();
  void cap_and_reduce();
  void close_step();
  void write_step(int t);
  void keep_pace(int done, int64_t now);
};

// After `done` steps at `now`: the pacer's rung for the remaining steps (pacing.hpp).
void Rollout::keep_pace(int done, int64_t now) {
  hgp_rung rung{n_samples, propagation, max_segments, component_budget};
  if (!pacer.after_step(done, now, propagations, segments_max, &rung)) return;
  n_samples = rung.mc_samples;
  propagation = rung.variance_at_centre;
  max_segments = rung.max_segments;
  component_budget = rung.component_budget < max_segments ? rung.component_budget : max_segments;
}

hgp_status Rollout::validate() {
  const hgp_rollout_request& r = request;
  n = model.n_x;
  nu = model.n_u;
  d = n + nu;
  n_points = ut_point_count(d);
  if (result && result->n_x != n) return HGP_ERR_MODEL_MISMATCH;
  if (result && (!result->n_components || !result->mode || !result->weight || !result->mean ||
                 !result->cov))
    return HGP_ERR_NULL_ARGUMENT;
  if (moments && (moments->n_x != n || moments->n_modes != model.n_modes)) return HGP_ERR_MODEL_MISMATCH;
  if (moments && (!moments->mean || !moments->cov || !moments->mode_prob)) return HGP_ERR_NULL_ARGUMENT;
  if (cost_out && !cost) return HGP_ERR_NULL_ARGUMENT;
  if (cost_out && (!cost_out->step_mean || !cost_out->step_sd)) return HGP_ERR_NULL_ARGUMENT;
  if (r.horizon < 1 || r.mc_samples < 0 || r.max_segments < 0 || r.deadline_ns < 0 ||
      r.variance_at_centre < HGP_PROPAGATE_UNSCENTED || r.variance_at_centre > HGP_PROPAGATE_LINEARISED ||
      r.pace_min_mc_samples < 0 ||
      (r.ignore_reset_maps != 0 && r.ignore_reset_maps != 1) || r.component_budget < 0)
    return HGP_ERR_BAD_REQUEST;
  propagation = r.variance_at_centre;
  if (r.horizon > ws.limits.max_horizon) return HGP_ERR_OVER_LIMIT;
  n_samples = r.mc_samples == 0 ? ws.limits.mc_samples : r.mc_samples;
  max_segments = r.max_segments == 0 ? ws.limits.max_segments : r.max_segments;
  if (n_samples > ws.limits.mc_samples || max_segments > ws.limits.max_segments ||
      r.component_budget > max_segments)
    return HGP_ERR_OVER_LIMIT;
  component_budget = r.component_budget;
  if (result && (result->capacity_steps < r.horizon + 1 || result->capacity_segments < max_segments))
    return HGP_ERR_OVER_LIMIT;
  if ((moments && moments->capacity_steps < r.horizon + 1) ||
      (cost_out && cost_out->capacity_steps < r.horizon + 1))
    return HGP_ERR_OVER_LIMIT;
  if (!r.x0_mean || !r.x0_cov) return HGP_ERR_NULL_ARGUMENT;
  if (!all_finite(r.x0_mean, n) || !all_finite(r.x0_cov, size_t(n) * n)) return HGP_ERR_BAD_REQUEST;
  if (!symmetric_psd(n, r.x0_cov, a.x_factor)) return HGP_ERR_BAD_REQUEST;
  if (r.initial_mode < -2 || r.initial_mode >= model.n_modes) return HGP_ERR_BAD_REQUEST;
  if (r.initial_mode == -1) {
    double total = 0;
    for (int i = 0; i < model.n_modes; ++i) total += model.initial_mode_prob[i];
    if (!(total > 0)) return HGP_ERR_BAD_REQUEST;
  }
  const hgp_policy& p = r.policy;
  if (!p.K || !p.k || !p.S) return HGP_ERR_NULL_ARGUMENT;
  if (p.n_steps != 1 && p.n_steps < r.horizon) return HGP_ERR_BAD_REQUEST;
  const size_t steps = size_t(p.n_steps);
  if (!all_finite(p.K, steps * nu * n) || !all_finite(p.k, steps * nu) ||
      !all_finite(p.S, steps * nu * nu))
    return HGP_ERR_BAD_REQUEST;
  for (size_t t = 0; t < steps; ++t)
    if (!symmetric_psd(nu, p.S + t * nu * nu, a.noise_factor)) return HGP_ERR_BAD_REQUEST;
  if ((p.u_min && !all_finite(p.u_min, nu)) || (p.u_max && !all_finite(p.u_max, nu)))
    return HGP_ERR_BAD_REQUEST;
  if (p.u_min && p.u_max)
    for (int i = 0; i < nu; ++i)
      if (p.u_min[i] > p.u_max[i]) return HGP_ERR_BAD_REQUEST;
  if (!ut_weights(d, r.ut.alpha, r.ut.beta, r.ut.kappa, &ut)) return HGP_ERR_BAD_REQUEST;
  for (int p = 0; p < n_points; ++p) {
    a.ut_point_weight[p] = p == 0 ? ut.mean_centre : ut.other;
    a.centre_point_weight[p] = p == 0 ? 1.0 : 0.0;
  }
  if (!(r.prune_weight < 1)) return HGP_ERR_BAD_REQUEST;  // also NaN
  prune_weight = r.prune_weight == 0 ? HGP_DEFAULT_PRUNE_WEIGHT : r.prune_weight > 0 ? r.prune_weight : 0;
  return cost_out ? validate_cost() : HGP_OK;
}

// The cost's kind, targets and weights; builds the joint's weight blockdiag(Q, R).
hgp_status Rollout::validate_cost() {
  const hgp_cost& c = *cost;
  if (c.kind != HGP_COST_QUADRATIC && c.kind != HGP_COST_SATURATING) return HGP_ERR_BAD_REQUEST;
  if (!c.x_target || !c.x_weight) return HGP_ERR_NULL_ARGUMENT;
  if (c.n_targets != 1 && c.n_targets < request.horizon + 1) return HGP_ERR_BAD_REQUEST;
  const size_t targets = size_t(c.n_targets);
  if (!all_finite(c.x_target, targets * n) || !all_finite(c.x_weight, size_t(n) * n) ||
      !symmetric_psd(n, c.x_weight, a.cost_scratch))
    return HGP_ERR_BAD_REQUEST;
  if (c.kind == HGP_COST_SATURATING && (c.u_weight || c.u_target)) return HGP_ERR_BAD_REQUEST;
  if (c.u_target && !all_finite(c.u_target, targets * nu)) return HGP_ERR_BAD_REQUEST;
  if (c.u_weight && (!all_finite(c.u_weight, size_t(nu) * nu) ||
                     !symmetric_psd(nu, c.u_weight, a.cost_scratch)))
    return HGP_ERR_BAD_REQUEST;
  cost_uses_joint = c.u_weight != nullptr;
  for (int i = 0; i < d * d; ++i) a.cost_weight[i] = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a.cost_weight[i * d + j] = c.x_weight[i * n + j];
  if (cost_uses_joint)
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nu; ++j) a.cost_weight[(n + i) * d + n + j] = c.u_weight[i * nu + j];
  return HGP_OK;
}

// Adds w E c and w E c^2 of step t's component: from its joint p(x, u) when the cost has
// an action term and the joint is given, else from p(x).
bool Rollout::add_cost(int t, double w, const double* x_mean, const double* x_cov,
                       const double* joint_mean, const double* joint_cov) {
  const hgp_cost& c = *cost;
  const size_t entry = c.n_targets == 1 ? 0 : size_t(t);
  double first = 0, second = 0;
  if (c.kind == HGP_COST_SATURATING) {
    if (!saturating_cost_moments(n, x_mean, x_cov, c.x_target + entry * n, c.x_weight, a.cost_scratch,
                                 &first, &second))
      return false;
  } else if (cost_uses_joint && joint_mean) {
    std::memcpy(a.cost_target, c.x_target + entry * n, sizeof(double) * n);
    for (int r = 0; r < nu; ++r) a.cost_target[n + r] = c.u_target ? c.u_target[entry * nu + r] : 0.0;
    quadratic_cost_moments(d, joint_mean, joint_cov, a.cost_target, a.cost_weight, a.cost_scratch,
                           &first, &second);
  } else {
    quadratic_cost_moments(n, x_mean, x_cov, c.x_target + entry * n, c.x_weight, a.cost_scratch,
                           &first, &second);
  }
  step_cost_first += w * first;
  step_cost_second += w * second;
  return std::isfinite(first) && std::isfinite(second);
}

// Writes step t's accumulated cost into the summary and starts the next step's.
hgp_status Rollout::close_step_cost(int t) {
  const double mean = step_cost_first;
  const double var = step_cost_second - mean * mean;
  cost_out->step_mean[t] = mean;
  cost_out->step_sd[t] = var > 0 ? std::sqrt(var) : 0.0;
  cost_out->total_mean += mean;
  cost_out->total_sd += cost_out->step_sd[t];
  cost_out->steps_written = t + 1;
  step_cost_first = step_cost_second = 0;
  return std::isfinite(mean) && std::isfinite(var) ? HGP_OK : HGP_ERR_NUMERICAL;
}

// The last step written: no action follows it, the cost is its state term.
hgp_status Rollout::final_step_cost(int t) {
  const size_t nn = size_t(n) * n;
  for (int s = 0; s < n_segments; ++s)
    if (!add_cost(t, a.seg_weight[s], a.seg_mean + size_t(s) * n, a.seg_cov + s * nn, nullptr, nullptr))
      return HGP_ERR_NUMERICAL;
  return close_step_cost(t);
}

// Keeps the heaviest of the modes' totals in a.mode_order (at most max_segments, or the
// component budget; ties: lower mode first), in ascending mode order, and reports the
// pruned mass; returns how many, with their total in *kept_total.
int Rollout::cap_modes(double* kept_total_out) {
  const int modes = model.n_modes;
  int alive = 0;
  double arrived = 0;
  for (int j = 0; j < modes; ++j)
    if (a.mode_total[j] > 0) {
      a.mode_order[alive++] = j;
      arrived += a.mode_total[j];
    }
  const double total = arrived + step_mass_dropped;
  step_mass_dropped = 0;
  // Insertion sort by weight descending, mode ascending: at most n_modes entries.
  for (int x = 1; x < alive; ++x) {
    const int key = a.mode_order[x];
    int y = x - 1;
    while (y >= 0 && a.mode_total[a.mode_order[y]] < a.mode_total[key]) {
      a.mode_order[y + 1] = a.mode_order[y];
      --y;
    }
    a.mode_order[y + 1] = key;
  }
  const int cap = component_budget > 0 ? component_budget : max_segments;
  int kept = alive < cap ? alive : cap;
  while (kept > 1 && a.mode_total[a.mode_order[kept - 1]] < prune_weight * arrived) --kept;
  double kept_total = 0;
  for (int c = 0; c < kept; ++c) kept_total += a.mode_total[a.mode_order[c]];
  if (kept_total < total) mass_pruned += (total - kept_total) / total;
  // Output in ascending mode order.
  for (int x = 1; x < kept; ++x) {
    const int key = a.mode_order[x];
    int y = x - 1;
    while (y >= 0 && a.mode_order[y] > key) {
      a.mode_order[y + 1] = a.mode_order[y];
      --y;
    }
    a.mode_order[y + 1] = key;
  }
  *kept_total_out = kept_total;
  return kept;
}

void Rollout::close_step() {
  if (component_budget > 0)
    cap_and_reduce();
  else
    cap_and_merge();
  if (n_segments > segments_max) segments_max = n_segments;
}

// One segment per kept mode: its arrivals moment-matched.
void Rollout::cap_and_merge() {
  double kept_total = 0;
  const int kept = cap_modes(&kept_total);
  const size_t nn = size_t(n) * n;
  const size_t seg_cap = ws.dims.segments;
  for (int c = 0; c < kept; ++c) {
    const int j = a.mode_order[c];
    a.seg_mode[c] = j;
    a.seg_weight[c] = a.mode_total[j] / kept_total;
    const size_t first = size_t(j) * seg_cap;
    merge_gaussians(n, a.child_count[j], a.child_weight + first, a.child_mean + first * n,
                    a.child_cov + first * nn, a.seg_mean + size_t(c) * n, a.seg_cov + c * nn);
  }
  n_segments = kept;
}

// The kept modes' arrivals reduced to the component budget (mixture_reduction.hpp); the
// segments in ascending mode order, a mode's in slot order.
void Rollout::cap_and_reduce() {
  double kept_total = 0;
  const int kept = cap_modes(&kept_total);
  const int modes = model.n_modes;
  const size_t nn = size_t(n) * n;
  const size_t seg_cap = ws.dims.segments;
  for (int j = 0, c = 0; j < modes; ++j) {
    if (c < kept && a.mode_order[c] == j) {
      ++c;
      continue;
    }
    a.child_count[j] = 0;
  }
  GroupedMixture mixture;
  mixture.n = n;
  mixture.groups = modes;
  mixture.stride = int(seg_cap);
  mixture.weight = a.child_weight;
  mixture.mean = a.child_mean;
  mixture.cov = a.child_cov;
  mixture.count = a.child_count;
  ReductionScratch scratch;
  scratch.pair_cost = a.pair_cost;
  scratch.log_det = a.child_log_det;
  scratch.pair = PairScratch{a.pair_weight, a.pair_mean, a.pair_cov, a.merged_mean, a.merged_cov, a.merged_factor};
  reduce_mixture(mixture, component_budget, scratch);
  int out = 0;
  for (int c = 0; c < kept; ++c) {
    const int j = a.mode_order[c];
    for (int k = 0; k < a.child_count[j]; ++k, ++out) {
      const size_t slot = size_t(j) * seg_cap + k;
      a.seg_mode[out] = j;
      a.seg_weight[out] = a.child_weight[slot] / kept_total;
      std::memcpy(a.seg_mean + size_t(out) * n, a.child_mean + slot * n, sizeof(double) * n);
      std::memcpy(a.seg_cov + out * nn, a.child_cov + slot * nn, sizeof(double) * nn);
    }
  }
  n_segments = out;
}

hgp_status Rollout::initial_segments() {
  const int modes = model.n_modes;
  const size_t nn = size_t(n) * n;
  const size_t seg_cap = ws.dims.segments;
  initial_mode = request.initial_mode;
  if (initial_mode == -2) {
    // The guard at (x0_mean, clip(K_0 x0_mean + k_0)).
    const PolicyStep first = policy_step(request.policy, n, nu, 0);
    double* xu = a.joint_mean;
    std::memcpy(xu, request.x0_mean, sizeof(double) * n);
    for (int r = 0; r < nu; ++r) xu[n + r] = 0;
    policy_action(first, xu, xu + n, xu + n);
    int32_t label = -1;
    if (!all_finite(xu, size_t(d))) return HGP_ERR_BAD_REQUEST;
    if (!svm_classify(model.guard, a.sv_rows, xu, 1, &label, nullptr, ws.scratch)) return HGP_ERR_NUMERICAL;
    if (label < 0 || label >= modes) return HGP_ERR_BAD_REQUEST;
    initial_mode = label;
  }
  for (int j = 0; j < modes; ++j) {
    a.child_count[j] = 0;
    a.mode_total[j] = 0;
  }
  for (int j = 0; j < modes; ++j) {
    const double w = initial_mode == -1 ? model.initial_mode_prob[j] : (j == initial_mode ? 1.0 : 0.0);
    if (!(w > 0)) continue;
    const size_t slot = size_t(j) * seg_cap;
    a.child_count[j] = 1;
    a.child_weight[slot] = w;
    a.mode_total[j] = w;
    std::memcpy(a.child_mean + slot * n, request.x0_mean, sizeof(double) * n);
    double* cov = a.child_cov + slot * nn;
    for (int c = 0; c < n; ++c)  // row-major in, symmetric average out
      for (int r = 0; r < n; ++r)
        cov[c * n + r] = 0.5 * (request.x0_cov[r * n + c] + request.x0_cov[c * n + r]);
  }
  close_step();
  return HGP_OK;
}

void Rollout::write_step(int t) {
  const size_t nn = size_t(n) * n;
  if (moments) {
    merge_gaussians(n, n_segments, a.seg_weight, a.seg_mean, a.seg_cov, moments->mean + size_t(t) * n,
                    moments->cov + size_t(t) * nn);
    double* prob = moments->mode_prob + size_t(t) * model.n_modes;
    for (int j = 0; j < model.n_modes; ++j) prob[j] = 0;
    for (int c = 0; c < n_segments; ++c) prob[a.seg_mode[c]] += a.seg_weight[c];
    moments->steps_written = t + 1;
  }
  if (!result) return;
  const size_t base = size_t(t) * result->capacity_segments;
  result->n_components[t] = n_segments;
  for (int c = 0; c < n_segments; ++c) {
    result->mode[base + c] = a.seg_mode[c];
    result->weight[base + c] = a.seg_weight[c];
    std::memcpy(result->mean + (base + c) * n, a.seg_mean + size_t(c) * n, sizeof(double) * n);
    // Symmetric, so column-major and row-major coincide.
    std::memcpy(result->cov + (base + c) * nn, a.seg_cov + c * nn, sizeof(double) * nn);
  }
  result->steps_written = t + 1;
}

// Propagates the split in a.split_mean / a.split_cov (n_xu) from mode `from_mode` into
// mode `to_mode` and stores it as an arrival of weight `weight`; factored: a.split_factor
// already holds split_cov's factor.
hgp_status Rollout::propagate_split(int from_mode, int to_mode, double weight, bool factored) {
  ++propagations;
  if (!factored && !factor_covariance(d, a.split_cov, a.split_factor, &repairs)) return HGP_ERR_NUMERICAL;
  // The mode's own dynamics add to x; a reset map gives the next state itself. Without
  // reset maps (the ablation) a mode change takes the destination's dynamics.
  const bool reset = to_mode != from_mode && request.ignore_reset_maps == 0;
  const GpView& gp = reset ? model.reset_gp[model.transition_index[from_mode * model.n_modes + to_mode]]
                           : model.mode_gp[to_mode];
  const size_t slot = size_t(to_mode) * ws.dims.segments + a.child_count[to_mode]++;
  double* mean = a.child_mean + slot * n;
  double* cov = a.child_cov + slot * size_t(n) * n;
  if (propagation == HGP_PROPAGATE_LINEARISED) {
    if (!gp_linearise(gp, a.split_mean, true, a.gp_mean, a.gp_jacobian, padded_points(n), a.expected_var,
                      ws.scratch))
      return HGP_ERR_NUMERICAL;
    flops += gp_linearise_flops(gp, true);
    linearised_moments(n, d, !reset, a.split_mean, a.split_factor, a.gp_mean, a.gp_jacobian,
                       a.linearised_scratch, mean, cov);
  } else {
    ut_sigma_points(ut, a.split_mean, a.split_factor, a.sigma_points);
    // The variance's UT expectation, or its value at the centre (sigma point 0).
    const bool centre = propagation == HGP_PROPAGATE_CENTRE_VARIANCE;
    const double* weights = centre ? a.centre_point_weight : a.ut_point_weight;
    if (!gp_predict_expected(gp, a.sigma_points, n_points, d, weights, true, a.gp_mean, a.expected_var,
                             ws.scratch))
      return HGP_ERR_NUMERICAL;
    flops += gp_predict_expected_flops(gp, n_points, centre ? 1 : n_points);
    for (int p = 0; p < n_points; ++p) {
      const double* x = a.sigma_points + size_t(p) * d;
      const double* f = a.gp_mean + size_t(p) * n;
      double* y = a.sigma_outputs + size_t(p) * n;
      for (int i = 0; i < n; ++i) y[i] = reset ? f[i] : x[i] + f[i];
    }
    ut_moments(ut, n, a.sigma_outputs, mean, cov);
  }
  for (int i = 0; i < n; ++i) cov[i * n + i] += a.expected_var[i] > 0 ? a.expected_var[i] : 0.0;
  // Check (and with a negative centre weight possibly repair) the UT's arrival; split_factor
  // is free again as scratch. A linearised arrival is (G L)(G L)^T plus a positive diagonal
  // (the loader requires noise_var > 0): its check is its segment's factorisation next step.
  if (propagation != HGP_PROPAGATE_LINEARISED && !factor_covariance(n, cov, a.split_factor, &repairs))
    return HGP_ERR_NUMERICAL;
  a.child_weight[slot] = weight;
  a.mode_total[to_mode] += weight;
  return HGP_OK;
}

hgp_status Rollout::process_segment(int t, const PolicyStep& policy, int s, int rank) {
  const int i = a.seg_mode[s];
  const double w = a.seg_weight[s];
  const int modes = model.n_modes;
  double* x_mean = a.seg_mean + size_t(s) * n;
  double* x_cov = a.seg_cov + size_t(s) * n * n;
  if (!factor_covariance(n, x_cov, a.x_factor, &repairs)) return HGP_ERR_NUMERICAL;

  // 1. p(x, u): exact unless the clip can act within kClipSigmas standard deviations.
  constexpr double kClipSigmas = 8;
  policy_joint_exact(policy, x_mean, x_cov, a.joint_mean, a.joint_cov);
  const bool joint_exact = !policy.clipped() || policy_clip_inactive(policy, a.joint_mean, a.joint_cov, kClipSigmas);
  if (!joint_exact)
    policy_joint_unscented(policy, ut, x_mean, a.x_factor, a.noise_factor, a.sigma_points,
                           a.sigma_outputs, a.joint_factor, a.joint_mean, a.joint_cov);
  if (cost_out && !add_cost(t, w, x_mean, x_cov, a.joint_mean, a.joint_cov)) return HGP_ERR_NUMERICAL;

  // 2. Guard split on antithetic draws of (x, e).
  const int N = n_samples;
  const int pairs = (N + 1) / 2;
  Rng rng(request.seed, uint64_t(t) * uint64_t(modes) + uint64_t(i) + (uint64_t(rank) << 32));
  rng.normals(a.normals, size_t(pairs) * d);
  draw_policy_samples(policy, x_mean, a.x_factor, a.noise_factor, a.normals, N, a.samples);
  // The linearised guard where it has been certifying samples; after kLinearMisses
  // batches in a row in which it certified fewer than half (a large gamma, wide
  // components: then it costs more than it saves), the next batches go to the guard's
  // own path directly: kLinearRest of them, twice as many after each rest that ended in
  // misses again (up to kLongestLinearRest), so a guard it never certifies (the arm's)
  // is rarely tried. Labels are libsvm's either way.
  constexpr int kLinearMisses = 4, kLinearRest = 16, kLongestLinearRest = 1024;
  GuardLinearCounts counts;
  if (linear_rest > 0) {
    --linear_rest;
    if (!svm_classify(model.guard, a.sv_rows, a.samples, N, a.sample_label, nullptr, ws.scratch))
      return HGP_ERR_NUMERICAL;
    counts.exact = N;
  } else {
    if (!guard_classify_linearised(model.guard, a.sv_rows, a.joint_mean, a.samples, N, a.sample_label,
                                   &counts, ws.scratch))
      return HGP_ERR_NUMERICAL;
    const bool missed = 2 * counts.linear < N;
    linear_misses = missed ? linear_misses + 1 : 0;
    if (!missed) linear_rest_length = 0;
    if (linear_misses >= kLinearMisses) {
      linear_misses = 0;
      linear_rest_length = linear_rest_length == 0 ? kLinearRest : std::min(2 * linear_rest_length, kLongestLinearRest);
      linear_rest = linear_rest_length;
    }
  }
  guard_samples += counts.linear + counts.exact;
  guard_exact_samples += counts.exact;
  flops += guard_linear_flops_per_point(model.guard) * double(counts.linear) +
           (kGuardFastDefault ? svm_fast_flops_per_point(model.guard) : svm_flops_per_point(model.guard)) *
               double(counts.exact);

  for (int j = 0; j < modes; ++j) a.dest_count[j] = 0;
  int not_in_table = 0;
  for (int k = 0; k < N; ++k) {
    int j = a.sample_label[k];
    if (j < 0 || j >= modes || (j != i && model.transition_index[i * modes + j] < 0)) {
      j = i;
      ++not_in_table;
    }
    a.sample_label[k] = j;
    ++a.dest_count[j];
  }
  mass_not_in_table += w * double(not_in_table) / N;

  // 3. Split and propagate each destination (but splits too light to matter).
  int heaviest = 0;
  for (int j = 1; j < modes; ++j)
    if (a.dest_count[j] > a.dest_count[heaviest]) heaviest = j;
  for (int j = 0; j < modes; ++j) {
    const int count = a.dest_count[j];
    if (count == 0) continue;
    const double weight = w * double(count) / N;
    if (weight < prune_weight && j != heaviest) {
      step_mass_dropped += weight;
      continue;
    }
    const bool whole = count == N;  // the joint itself, whose factor the policy gives when exact
    if (whole) {
      std::memcpy(a.split_mean, a.joint_mean, sizeof(double) * d);
      std::memcpy(a.split_cov, a.joint_cov, sizeof(double) * d * d);
      if (joint_exact) policy_joint_factor(policy, a.x_factor, a.noise_factor, a.split_factor);
    } else {
      for (int r = 0; r < d; ++r) a.split_mean[r] = 0;
      for (int k = 0; k < N; ++k)
        if (a.sample_label[k] == j) {
          const double* xu = a.samples + size_t(k) * d;
          for (int r = 0; r < d; ++r) a.split_mean[r] += xu[r];
        }
      for (int r = 0; r < d; ++r) a.split_mean[r] /= count;
      for (int r = 0; r < d * d; ++r) a.split_cov[r] = 0;
      for (int k = 0; k < N; ++k)
        if (a.sample_label[k] == j) {
          const double* xu = a.samples + size_t(k) * d;
          for (int c = 0; c < d; ++c) {
            const double dc = xu[c] - a.split_mean[c];
            for (int r = c; r < d; ++r) a.split_cov[c * d + r] += (xu[r] - a.split_mean[r]) * dc;
          }
        }
      // C_j = (scatter + nu C) / (n_j - 1 + nu), scatter = (n_j - 1) S_j.
      const double prior = d;
      const double denominator = (count - 1) + prior;
      for (int c = 0; c < d; ++c)
        for (int r = c; r < d; ++r)
          a.split_cov[c * d + r] =
              (a.split_cov[c * d + r] + prior * a.joint_cov[c * d + r]) / denominator;
      symmetrize_from_lower(d, a.split_cov);
    }
    const hgp_status status = propagate_split(i, j, weight, whole && joint_exact);
    if (status != HGP_OK) return status;
  }
  return HGP_OK;
}

hgp_status Rollout::step(int t) {
  const PolicyStep policy = policy_step(request.policy, n, nu, t);
  if (psd_cholesky(nu, policy.noise, a.noise_factor) == FactorResult::kIndefinite)
    return HGP_ERR_BAD_REQUEST;  // validated; unreachable
  for (int j = 0; j < model.n_modes; ++j) {
    a.child_count[j] = 0;
    a.mode_total[j] = 0;
  }
  segment_steps += n_segments;
  if (propagation != HGP_PROPAGATE_UNSCENTED) centre_segment_steps += n_segments;
  for (int s = 0, rank = 0; s < n_segments; ++s) {
    rank = s > 0 && a.seg_mode[s] == a.seg_mode[s - 1] ? rank + 1 : 0;  // segments are by mode
    const hgp_status status = process_segment(t, policy, s, rank);
    if (status != HGP_OK) return status;
  }
  if (cost_out) {
    const hgp_status status = close_step_cost(t);
    if (status != HGP_OK) return status;
  }
  close_step();
  return HGP_OK;
}

}  // namespace
}  // namespace hgp

extern "C" void hgp_rollout_request_init(hgp_rollout_request* request) {
  if (!request) return;
  std::memset(request, 0, sizeof(*request));
  request->initial_mode = -1;
  request->ut.alpha = 1;
  request->ut.beta = 0;
  request->ut.kappa = 2;
}

extern "C" size_t hgp_result_size(int32_t n_x, int32_t max_horizon, int32_t max_segments) {
  if (n_x <= 0 || max_horizon < 0 || max_segments <= 0) return 0;
  const size_t steps = size_t(max_horizon) + 1, segs = size_t(max_segments), n = size_t(n_x);
  const size_t doubles = steps * segs * (1 + n + n * n);
  const size_t ints = steps + steps * segs;
  return doubles * sizeof(double) + ints * sizeof(int32_t);
}

extern "C" hgp_status hgp_result_bind(hgp_rollout_result* result, int32_t n_x, int32_t max_horizon,
                                      int32_t max_segments, void* memory, size_t bytes) {
  if (!result || !memory) return HGP_ERR_NULL_ARGUMENT;
  if (n_x <= 0 || max_horizon < 0 || max_segments <= 0 || max_horizon > hgp::kMaxHorizonLimit ||
      max_segments > hgp::kMaxSegmentsLimit)
    return HGP_ERR_BAD_LIMITS;
  if (reinterpret_cast<uintptr_t>(memory) % alignof(double) != 0) return HGP_ERR_BAD_ALIGNMENT;
  if (bytes < hgp_result_size(n_x, max_horizon, max_segments)) return HGP_ERR_WORKSPACE_TOO_SMALL;
  const size_t steps = size_t(max_horizon) + 1, segs = size_t(max_segments), n = size_t(n_x);
  auto* doubles = static_cast<double*>(memory);
  result->capacity_steps = int32_t(steps);
  result->capacity_segments = max_segments;
  result->n_x = n_x;
  result->steps_written = 0;
  result->weight = doubles;
  result->mean = result->weight + steps * segs;
  result->cov = result->mean + steps * segs * n;
  auto* ints = reinterpret_cast<int32_t*>(result->cov + steps * segs * n * n);
  result->n_components = ints;
  result->mode = ints + steps;
  std::memset(result->n_components, 0, sizeof(int32_t) * steps);
  return HGP_OK;
}

namespace hgp {
namespace {

// One rollout into whichever outputs are given (validated by Rollout::validate).
// exact: never paced. extra (may be NULL): the batch's statistics.
hgp_status run_rollout(const hgp_model* model, hgp_workspace* workspace, const hgp_rollout_request* request,
                       bool exact, hgp_rollout_result* result, hgp_moments* moments, const hgp_cost* cost,
                       hgp_cost_summary* cost_out, hgp_rollout_stats* stats, hgp_batch_stats* extra) {
  const int64_t start = monotonic_ns();
  if (stats) std::memset(stats, 0, sizeof(*stats));
  if (result) result->steps_written = 0;
  if (moments) moments->steps_written = 0;
  if (cost_out) {
    cost_out->steps_written = 0;
    cost_out->total_mean = cost_out->total_sd = 0;
  }
  Rollout rollout(model->view, *workspace, *request, result, moments, cost, cost_out);
  workspace->scratch.release(0);
  workspace->scratch.reset_high_water();
  hgp_status status = rollout.validate();
  int steps_completed = 0;
  if (status == HGP_OK) {
    status = rollout.initial_segments();
    if (status == HGP_OK) rollout.write_step(0);
    // Exact requests are never paced.
    rollout.pacer.start(monotonic_ns(), request->horizon, request->deadline_ns,
                        exact ? 0 : request->pace_min_mc_samples);
    for (int t = 0; t < request->horizon && status == HGP_OK; ++t) {
      status = rollout.step(t);
      if (status != HGP_OK) break;
      rollout.write_step(t + 1);
      steps_completed = t + 1;
      if (request->deadline_ns > 0 && t + 1 < request->horizon) {
        const int64_t now = monotonic_ns();
        if (now >= request->deadline_ns) {
          status = HGP_ERR_DEADLINE;
          break;
        }
        rollout.keep_pace(t + 1, now);
      }
    }
    if (cost_out && (status == HGP_OK || status == HGP_ERR_DEADLINE)) {
      const hgp_status cost_status = rollout.final_step_cost(steps_completed);
      if (cost_status != HGP_OK) status = cost_status;
    }
  }
  workspace->last_flops = rollout.flops;
  if (stats) {
    stats->steps_completed = steps_completed;
    stats->segments_max = rollout.segments_max;
    stats->mc_samples = rollout.n_samples;
    stats->mass_pruned = rollout.mass_pruned;
    stats->mass_not_in_table = rollout.mass_not_in_table;
    stats->covariance_repairs = rollout.repairs.covariance_repairs;
    stats->jitter_escalations = rollout.repairs.jitter_escalations;
    stats->workspace_high_water = workspace->scratch.high_water();
    stats->workspace_bytes = workspace->bytes;
    stats->elapsed_seconds = double(monotonic_ns() - start) * 1e-9;
    stats->paced_at_step = rollout.pacer.paced_at_step();
    stats->max_segments_used = rollout.max_segments;
    stats->variance_at_centre_used = rollout.propagation;
    stats->guard_samples = rollout.guard_samples;
    stats->guard_exact_samples = rollout.guard_exact_samples;
  }
  if (extra) {
    extra->initial_mode_used = rollout.initial_mode;
    extra->segment_steps = rollout.segment_steps;
    extra->centre_segment_steps = rollout.centre_segment_steps;
  }
  return status;
}

}  // namespace
}  // namespace hgp

extern "C" hgp_status hgp_rollout(const hgp_model* model, hgp_workspace* workspace,
                                  const hgp_rollout_request* request, hgp_rollout_result* result,
                                  hgp_rollout_stats* stats) {
  if (stats) std::memset(stats, 0, sizeof(*stats));
  if (!model || !workspace || !request || !result) return HGP_ERR_NULL_ARGUMENT;
  if (!hgp::workspace_matches(*workspace, model)) return HGP_ERR_MODEL_MISMATCH;
  return hgp::run_rollout(model, workspace, request, false, result, nullptr, nullptr, nullptr, stats, nullptr);
}

extern "C" hgp_status hgp_rollout_batch(const hgp_model* model, hgp_workspace* workspace,
                                        const hgp_batch_request* request, hgp_rollout_result* results,
                                        hgp_moments* moments, hgp_cost_summary* costs,
                                        hgp_batch_stats* stats) {
  if (!model || !workspace || !request) return HGP_ERR_NULL_ARGUMENT;
  if (!hgp::workspace_matches(*workspace, model)) return HGP_ERR_MODEL_MISMATCH;
  const int32_t count = request->n_candidates;
  if (count < 1) return HGP_ERR_BAD_REQUEST;
  if (!request->policies) return HGP_ERR_NULL_ARGUMENT;
  if (costs && !request->cost) return HGP_ERR_NULL_ARGUMENT;
  // One rung for every candidate, or their random numbers would not be common.
  if (request->base.pace_min_mc_samples != 0 && count > 1) return HGP_ERR_BAD_REQUEST;
  if (request->exact != 0 && request->exact != 1) return HGP_ERR_BAD_REQUEST;
  for (int32_t c = 0; c < count; ++c) {
    if (results) results[c].steps_written = 0;
    if (moments) moments[c].steps_written = 0;
    if (costs) costs[c].steps_written = 0;
    if (stats) std::memset(stats + c, 0, sizeof(*stats));
  }
  hgp_rollout_request one = request->base;
  for (int32_t c = 0; c < count; ++c) {
    one.policy = request->policies[c];  // same seed: common random numbers
    const hgp_status status =
        hgp::run_rollout(model, workspace, &one, request->exact != 0, results ? results + c : nullptr,
                         moments ? moments + c : nullptr, request->cost, costs ? costs + c : nullptr,
                         stats ? &stats[c].rollout : nullptr, stats ? stats + c : nullptr);
    if (status != HGP_OK) return status;
  }
  return HGP_OK;
}

extern "C" size_t hgp_moments_size(int32_t n_x, int32_t n_modes, int32_t max_horizon) {
  if (n_x <= 0 || n_modes <= 0 || max_horizon < 0) return 0;
  const size_t steps = size_t(max_horizon) + 1, n = size_t(n_x);
  return steps * (n + n * n + size_t(n_modes)) * sizeof(double);
}

extern "C" hgp_status hgp_moments_bind(hgp_moments* moments, int32_t n_x, int32_t n_modes,
                                       int32_t max_horizon, void* memory, size_t bytes) {
  if (!moments || !memory) return HGP_ERR_NULL_ARGUMENT;
  if (n_x <= 0 || n_modes <= 0 || max_horizon < 0 || max_horizon > hgp::kMaxHorizonLimit)
    return HGP_ERR_BAD_LIMITS;
  if (reinterpret_cast<uintptr_t>(memory) % alignof(double) != 0) return HGP_ERR_BAD_ALIGNMENT;
  if (bytes < hgp_moments_size(n_x, n_modes, max_horizon)) return HGP_ERR_WORKSPACE_TOO_SMALL;
  const size_t steps = size_t(max_horizon) + 1, n = size_t(n_x);
  moments->capacity_steps = int32_t(steps);
  moments->n_x = n_x;
  moments->n_modes = n_modes;
  moments->steps_written = 0;
  moments->mean = static_cast<double*>(memory);
  moments->cov = moments->mean + steps * n;
  moments->mode_prob = moments->cov + steps * n * n;
  return HGP_OK;
}

extern "C" size_t hgp_cost_summary_size(int32_t max_horizon) {
  if (max_horizon < 0) return 0;
  return 2 * (size_t(max_horizon) + 1) * sizeof(double);
}

extern "C" hgp_status hgp_cost_summary_bind(hgp_cost_summary* summary, int32_t max_horizon, void* memory,
                                            size_t bytes) {
  if (!summary || !memory) return HGP_ERR_NULL_ARGUMENT;
  if (max_horizon < 0 || max_horizon > hgp::kMaxHorizonLimit) return HGP_ERR_BAD_LIMITS;
  if (reinterpret_cast<uintptr_t>(memory) % alignof(double) != 0) return HGP_ERR_BAD_ALIGNMENT;
  if (bytes < hgp_cost_summary_size(max_horizon)) return HGP_ERR_WORKSPACE_TOO_SMALL;
  const size_t steps = size_t(max_horizon) + 1;
  summary->capacity_steps = int32_t(steps);
  summary->steps_written = 0;
  summary->step_mean = static_cast<double*>(memory);
  summary->step_sd = summary->step_mean + steps;
  summary->total_mean = summary->total_sd = 0;
  return HGP_OK;
}

extern "C" hgp_status hgp_guard_predict(const hgp_model* model, hgp_workspace* workspace,
                                        const double* xu, int32_t* mode, double* decision_values) {
  if (!model || !workspace || !xu || !mode) return HGP_ERR_NULL_ARGUMENT;
  if (!hgp::workspace_matches(*workspace, model)) return HGP_ERR_MODEL_MISMATCH;
  const hgp::SvmView& guard = model->view.guard;
  if (!hgp::all_finite(xu, size_t(model->view.n_x + model->view.n_u))) return HGP_ERR_BAD_REQUEST;
  if (!hgp::svm_classify(guard, workspace->arrays.sv_rows, xu, 1, mode, decision_values,
                         workspace->scratch))
    return HGP_ERR_NUMERICAL;
  return HGP_OK;
}

extern "C" hgp_status hgp_gp_predict(const hgp_model* model, hgp_workspace* workspace, int32_t mode,
                                     int32_t transition, const double* xu, double* mean,
                                     double* variance) {
  if (!model || !workspace || !xu || !mean || !variance) return HGP_ERR_NULL_ARGUMENT;
  if (!hgp::workspace_matches(*workspace, model)) return HGP_ERR_MODEL_MISMATCH;
  const hgp::ModelView& v = model->view;
  const hgp::GpView* gp = nullptr;
  if (transition < 0 && mode >= 0 && mode < v.n_modes) gp = &v.mode_gp[mode];
  if (mode < 0 && transition >= 0 && transition < v.n_transitions) gp = &v.reset_gp[transition];
  if (!gp) return HGP_ERR_BAD_REQUEST;
  if (!hgp::all_finite(xu, size_t(v.n_x + v.n_u))) return HGP_ERR_BAD_REQUEST;
  if (!hgp::gp_predict(*gp, xu, 1, true, mean, variance, workspace->scratch))
    return HGP_ERR_NUMERICAL;
  return HGP_OK;
}
