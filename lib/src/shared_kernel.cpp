// shared_kernel.cpp - the derived arrays of shared-kernel GPs (shared_kernel.hpp).
#include "shared_kernel.hpp"

#include <Eigen/Core>
#include <cmath>
#include <cstring>

namespace hgp {

bool has_shared_kernel(const GpView& gp) {
  if (gp.n_out < 2) return false;
  const size_t ls = size_t(gp.n_in), z = size_t(gp.n_in) * gp.n_inducing;
  for (int d = 1; d < gp.n_out; ++d)
    if (std::memcmp(gp.lengthscale, gp.lengthscale + d * ls, ls * sizeof(double)) != 0 ||
        std::memcmp(gp.inducing, gp.inducing + d * z, z * sizeof(double)) != 0)
      return false;
  return true;
}

size_t shared_kernel_doubles(const GpView& gp) {
  const size_t m = size_t(gp.n_inducing), n_out = size_t(gp.n_out);
  return m * n_out + m * m * n_out;
}

bool derive_shared_kernel(GpView* gp, double* memory) {
  using Matrix = Eigen::MatrixXd;
  using ConstMap = Eigen::Map<const Matrix>;
  const int m = gp->n_inducing, n_out = gp->n_out;
  for (int d = 0; d < n_out; ++d)
    for (int i = 0; i < m; ++i) {
      const double a = gp->chol_kuu[size_t(d) * m * m + size_t(i) * m + i];
      const double b = gp->chol_b[size_t(d) * m * m + size_t(i) * m + i];
      if (!(std::isfinite(a) && a != 0 && std::isfinite(b) && b != 0)) return false;
    }
  double* scaled_weights = memory;
  double* variance_form = memory + size_t(m) * n_out;
  const ConstMap l0(gp->chol_kuu, m, m);
  for (int d = 0; d < n_out; ++d) {
    const double s = gp->signal_var[d];
    for (int j = 0; j < m; ++j) scaled_weights[size_t(d) * m + j] = s * gp->weights[size_t(d) * m + j];
    const ConstMap ld(gp->chol_kuu + size_t(d) * m * m, m, m);
    const ConstMap lb(gp->chol_b + size_t(d) * m * m, m, m);
    Matrix t = ld.triangularView<Eigen::Lower>().solve(l0.triangularView<Eigen::Lower>().toDenseMatrix());
    t *= s;
    const Matrix u = lb.triangularView<Eigen::Lower>().solve(t);
    Eigen::Map<Matrix> n(variance_form + size_t(d) * m * m, m, m);
    n.noalias() = t.transpose() * t;
    n.noalias() -= u.transpose() * u;
    n = 0.5 * (n + n.transpose()).eval();  // exactly symmetric
    if (!n.allFinite()) return false;
  }
  gp->shared_scaled_weights = scaled_weights;
  gp->shared_variance_form = variance_form;
  return true;
}

}  // namespace hgp
