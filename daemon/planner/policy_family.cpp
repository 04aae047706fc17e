// policy_family.cpp - the candidate policies of hgp-plan (policy_family.hpp).
#include "policy_family.hpp"

#include <algorithm>

namespace hgpd {

std::vector<double> PolicyFamily::identity() const {
  std::vector<double> theta(size_t(dims()), 0.0);
  theta[0] = 1.0;
  return theta;
}

double PolicyFamily::offset(const std::vector<double>& theta, int t, int a) const {
  const int m = base_.n_u;
  auto knot = [&](int j) { return theta[size_t(1 + j * m + a)]; };
  if (knots_ == 1) return knot(0);
  const double position = double(std::clamp(t, 0, base_.horizon)) * (knots_ - 1) / base_.horizon;
  const int left = std::min(int(position), knots_ - 2);
  const double w = position - left;
  return (1.0 - w) * knot(left) + w * knot(left + 1);
}

std::vector<double> PolicyFamily::offsets(const std::vector<double>& theta) const {
  const int m = base_.n_u;
  std::vector<double> k(base_.k);
  for (int t = 0; t < base_.policy_steps; ++t)
    for (int a = 0; a < m; ++a) {
      double& v = k[size_t(t * m + a)];
      v = theta[0] * v + offset(theta, t, a);
    }
  return k;
}

int PolicyFamily::gain_steps() const {
  const size_t per_step = size_t(base_.n_u) * size_t(base_.n_x);
  for (int t = 1; t < base_.policy_steps; ++t)
    if (!std::equal(base_.K.begin(), base_.K.begin() + long(per_step), base_.K.begin() + long(t * per_step)))
      return base_.policy_steps;
  return 1;
}

std::vector<double> PolicyFamily::gains(const std::vector<double>& theta) const {
  const size_t n = size_t(gain_steps()) * size_t(base_.n_u) * size_t(base_.n_x);
  std::vector<double> K(base_.K.begin(), base_.K.begin() + long(n));
  for (double& v : K) v *= theta[0];
  return K;
}

hgp::Scenario PolicyFamily::scenario(const std::vector<double>& theta) const {
  hgp::Scenario s = base_;
  for (double& v : s.K) v *= theta[0];
  s.k = offsets(theta);
  return s;
}

}  // namespace hgpd
