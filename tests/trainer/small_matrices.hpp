// small_matrices.hpp - literals for the trainer tests' hand-written vectors and 2 x 2 matrices.
#pragma once

#include <Eigen/Core>
#include <initializer_list>

namespace hgp_test {

inline Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(values.size());
  int i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

// [[a, b], [c, d]]
inline Eigen::MatrixXd mat2(double a, double b, double c, double d) {
  Eigen::MatrixXd m(2, 2);
  m << a, b, c, d;
  return m;
}

}  // namespace hgp_test
