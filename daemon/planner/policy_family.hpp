// policy_family.hpp - the candidate policies hgp-plan searches over: the scenario's policy
// u_t = K_t x_t + k_t + e_t (the hand-tuned controller) with its gains scaled about its set
// point and an offset trajectory added,
//   K_t -> s K_t,   k_t -> s k_t + d(t),
// so that s = 1, d = 0 is the hand-tuned controller and s alone stiffens or softens it
// without moving what it tracks (a PD controller K = -[Kp, Kd], k_t = Kp q_ref,t keeps
// tracking q_ref,t). d(t) is piecewise linear in t between `knots` values per action spread
// evenly over 0..horizon (1 knot: a constant offset). theta = (s, d_knot0, .., d_knot(J-1)),
// each d_knot holding one value per action.
#pragma once

#include <vector>

#include "scenario.hpp"

namespace hgpd {

class PolicyFamily {
 public:
  PolicyFamily(const hgp::Scenario& base, int knots) : base_(base), knots_(knots) {}

  int dims() const { return 1 + knots_ * base_.n_u; }
  // theta of the hand-tuned controller: (1, 0, .., 0).
  std::vector<double> identity() const;
  // d(t) for action a.
  double offset(const std::vector<double>& theta, int t, int a) const;
  // The candidate's offsets k_t (policy_steps x n_u) and gains K_t, flat row-major as in
  // hgp::Scenario (gain_steps x n_u x n_x; gain_steps = 1 when the base's K is constant).
  std::vector<double> offsets(const std::vector<double>& theta) const;
  std::vector<double> gains(const std::vector<double>& theta) const;
  int gain_steps() const;
  // The base scenario with the candidate's policy (for --policy-out: a scenario file that
  // hgp-sim --policy runs and hgp-train eval predicts).
  hgp::Scenario scenario(const std::vector<double>& theta) const;

  const hgp::Scenario& base() const { return base_; }
  int knots() const { return knots_; }

 private:
  const hgp::Scenario& base_;
  int knots_;
};

}  // namespace hgpd
