// hgp-sim --policy's policy: reading, matching the experiment, and drawing actions.
#include "linear_policy.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "sim_random.hpp"

namespace hgp {

bool LinearPolicy::load(const std::string& path, const PolicyShape& shape, std::string* error) {
  Scenario s;
  if (!read_scenario(path, &s, error)) return false;
  auto mismatch = [&](const std::string& what, const std::string& theirs, const std::string& ours) {
    *error = path + ": " + what + " " + theirs + ", the " + shape.experiment + "'s is " + ours;
    return false;
  };
  if (s.n_x != shape.n_x) return mismatch("state dimension", std::to_string(s.n_x), std::to_string(shape.n_x));
  if (s.n_u != shape.n_u) return mismatch("action dimension", std::to_string(s.n_u), std::to_string(shape.n_u));
  if (s.horizon != shape.horizon) return mismatch("horizon", std::to_string(s.horizon), std::to_string(shape.horizon));
  if (std::fabs(s.dt - shape.dt) > 1e-12 * shape.dt)
    return mismatch("dt", std::to_string(s.dt) + " s", std::to_string(shape.dt) + " s");
  noise_factor_.clear();
  for (int t = 0; t < s.policy_steps; ++t) {
    // S_t is PSD (validated), possibly singular: the factor from its eigen decomposition.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(Eigen::MatrixXd(s.noise_cov(t)));
    noise_factor_.push_back(eigen.eigenvectors() * eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal());
  }
  scenario_ = std::move(s);
  return true;
}

Eigen::VectorXd LinearPolicy::act(int t, const Eigen::VectorXd& x, std::mt19937_64& rng, int* clipped) const {
  const Scenario& s = scenario_;
  const int step = s.policy_steps == 1 ? 0 : std::min(t, s.policy_steps - 1);
  Eigen::VectorXd z(s.n_u);
  for (int i = 0; i < s.n_u; ++i) z[i] = standard_normal(rng);
  Eigen::VectorXd u = s.gain(step) * x + s.offset(step) + noise_factor_[size_t(step)] * z;
  for (int i = 0; i < s.n_u; ++i) {
    const double low = s.u_min.empty() ? -INFINITY : s.u_min[size_t(i)];
    const double high = s.u_max.empty() ? INFINITY : s.u_max[size_t(i)];
    if (u[i] < low || u[i] > high) ++*clipped;
    u[i] = std::clamp(u[i], low, high);
  }
  return u;
}

}  // namespace hgp
