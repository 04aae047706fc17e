#include "shared_vfe_bound.hpp"

#include <cmath>
#include <utility>

#include "numeric_constants.hpp"
#include "sparse_gp_trainer.hpp"

namespace hgp {
namespace {

// Frobenius inner product of two matrices of the same shape.
double inner(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a.array() * b.array()).sum(); }

}  // namespace

SharedVfeBound::SharedVfeBound(Eigen::MatrixXd inputs, Eigen::MatrixXd targets, Eigen::MatrixXd inducing,
                               bool train_inducing, double kuu_jitter)
    : SharedKernelObjective(static_cast<int>(inputs.cols()), static_cast<int>(targets.cols()),
                            train_inducing ? static_cast<int>(inducing.size()) : 0),
      n_(static_cast<int>(inputs.rows())),
      m_(static_cast<int>(inducing.cols())),
      train_inducing_(train_inducing),
      base_jitter_(kuu_jitter),
      x_(std::move(inputs)),
      y_(std::move(targets)),
      inducing_(std::move(inducing)) {
  y_sq_ = y_.colwise().squaredNorm().transpose();
  chol_b_.assign(size_t(n_outputs_), Eigen::MatrixXd(m_, m_));
  values_.setZero(n_outputs_);
}

bool SharedVfeBound::Factorise(const double* params) {
  for (int i = 0; i < NumParameters(); ++i)
    if (!std::isfinite(params[i])) return false;
  inv_lengthscale_ = (-Eigen::Map<const Eigen::VectorXd>(params, n_in_)).array().exp().matrix();
  signal_var_.resize(n_outputs_);
  noise_var_.resize(n_outputs_);
  for (int k = 0; k < n_outputs_; ++k) {
    signal_var_(k) = std::exp(params[n_in_ + kNumKernelScalars * k]);
    noise_var_(k) = std::exp(params[n_in_ + kNumKernelScalars * k + 1]);
  }
  if (!inv_lengthscale_.allFinite() || !signal_var_.allFinite() || !noise_var_.allFinite() ||
      !(signal_var_.array() > 0).all() || !(noise_var_.array() > 0).all())
    return false;
  if (train_inducing_) inducing_ = Eigen::Map<const Eigen::MatrixXd>(params + NumParameters() - n_tail_, n_in_, m_);

  x_scaled_.noalias() = x_ * inv_lengthscale_.asDiagonal();
  const Eigen::VectorXd x_sq = x_scaled_.rowwise().squaredNorm();
  z_scaled_.noalias() = (inv_lengthscale_.asDiagonal() * inducing_).transpose();
  const Eigen::VectorXd z_sq = z_scaled_.rowwise().squaredNorm();
  se_kernel_scaled(z_scaled_, z_sq, x_scaled_, x_sq, 1.0, &r_uf_);
  se_kernel_scaled(z_scaled_, z_sq, z_scaled_, z_sq, 1.0, &r_uu_);
  r_uu_.diagonal().setOnes();
  if (!cholesky_with_jitter(r_uu_, 0.0, 1.0, base_jitter_, &chol_uu_, &last_jitter_, &jitter_escalations_))
    return false;
  a_tilde_ = r_uf_;
  chol_uu_.triangularView<Eigen::Lower>().solveInPlace(a_tilde_);
  p_.setZero(m_, m_);
  p_.selfadjointView<Eigen::Lower>().rankUpdate(a_tilde_);
  p_.triangularView<Eigen::StrictlyUpper>() = p_.transpose();

  c_.noalias() = a_tilde_ * y_;  // A~ Y, scaled per output below
  double unused_jitter = 0;
  long unused_escalations = 0;
  for (int k = 0; k < n_outputs_; ++k) {
    const double ratio = signal_var_(k) / noise_var_(k);
    if (!cholesky_with_jitter(ratio * p_, 1.0, 1.0, 0.0, &chol_b_[size_t(k)], &unused_jitter, &unused_escalations))
      return false;
    auto col = c_.col(k);
    chol_b_[size_t(k)].triangularView<Eigen::Lower>().solveInPlace(col);
    col *= std::sqrt(signal_var_(k)) / noise_var_(k);
  }
  return c_.allFinite();
}

bool SharedVfeBound::Evaluate(const double* params, double* value, double* gradient) {
  if (!Factorise(params)) return false;
  const double n = n_, trace_p = p_.trace();
  Eigen::VectorXd values(n_outputs_);
  for (int k = 0; k < n_outputs_; ++k) {
    const double s = noise_var_(k), ratio = signal_var_(k) / s;
    values(k) = 0.5 * n * (kLog2Pi + std::log(s)) + chol_b_[size_t(k)].diagonal().array().log().sum() +
                0.5 * (y_sq_(k) / s - c_.col(k).squaredNorm()) + 0.5 * ratio * (n - trace_p);
  }
  if (!values.allFinite()) return false;
  values_ = values;
  *value = values.sum();
  if (gradient == nullptr) return true;

  auto l_uu = chol_uu_.triangularView<Eigen::Lower>();
  // v_k = L_uu^-T L_B^-T c_k with L_uu = sqrt(a_k) L; residuals r_k = y_k - a_k R_uf^T v_k.
  Eigen::MatrixXd v = c_;  // (m x K)
  for (int k = 0; k < n_outputs_; ++k) {
    auto col = v.col(k);
    chol_b_[size_t(k)].triangularView<Eigen::Lower>().transpose().solveInPlace(col);
    col /= std::sqrt(signal_var_(k));
  }
  l_uu.transpose().solveInPlace(v);
  Eigen::MatrixXd residual = y_;  // (n x K)
  residual.noalias() -= r_uf_.transpose() * (v * signal_var_.asDiagonal());
  const Eigen::MatrixXd r_uf_residual = r_uf_ * residual;  // (m x K)

  // Q = L^-1 L^-T and H = L^-1 R_uu L^-T = I - jitter Q turn sums over K_uu's entries into
  // inner products with m x m matrices of each output.
  Eigen::MatrixXd l_inv = Eigen::MatrixXd::Identity(m_, m_);
  l_uu.solveInPlace(l_inv);
  const Eigen::MatrixXd q = l_inv * l_inv.transpose();
  const Eigen::MatrixXd h = Eigen::MatrixXd::Identity(m_, m_) - last_jitter_ * q;

  // Per output: C_k-like terms M = B^-1 - I and N = M + b P (a_k g_uu_k = 0.5 (a_k v v^T +
  // L^-T N L^-1)); their b-weighted sums feed the shared gradient.
  Eigen::MatrixXd m_sum = Eigen::MatrixXd::Zero(m_, m_), n_sum = Eigen::MatrixXd::Zero(m_, m_);
  Eigen::MatrixXd b_inv(m_, m_);
  for (int k = 0; k < n_outputs_; ++k) {
    const double a = signal_var_(k), s = noise_var_(k), ratio = a / s;
    auto l_b = chol_b_[size_t(k)].triangularView<Eigen::Lower>();
    b_inv.setIdentity();
    l_b.solveInPlace(b_inv);
    l_b.transpose().solveInPlace(b_inv);
    const double trace_binv = b_inv.trace();
    const auto v_k = v.col(k);
    gradient[n_in_ + kNumKernelScalars * k + 1] = -0.5 * residual.col(k).squaredNorm() / s +
                                                  0.5 * (n - m_ + trace_binv + ratio * trace_p) - 0.5 * n * ratio;
    b_inv.diagonal().array() -= 1.0;  // M
    const Eigen::MatrixXd n_k = b_inv + ratio * p_;
    const double sum_v = ratio * (inner(b_inv, p_) - v_k.dot(r_uf_residual.col(k)));
    const double sum_u = 0.5 * (a * v_k.dot(r_uu_ * v_k) + inner(n_k, h));
    const double trace_u = 0.5 * (a * v_k.squaredNorm() + inner(n_k, q));
    gradient[n_in_ + kNumKernelScalars * k] = sum_v + sum_u + last_jitter_ * trace_u + 0.5 * n * ratio;
    m_sum += ratio * b_inv;
    n_sum += n_k;
  }

  // V = (L^-T M_sum A~ - sum_k b_k v_k r_k^T) o R_uf and U = 0.5 (sum_k a_k v_k v_k^T +
  // L^-T N_sum L^-1) o R_uu: the summed dF/dK o K of VfeBound.
  l_uu.transpose().solveInPlace(m_sum);
  Eigen::MatrixXd v_sum = m_sum * a_tilde_;  // (m x n)
  v_sum.noalias() -= (v * (signal_var_.array() / noise_var_.array()).matrix().asDiagonal()) * residual.transpose();
  v_sum.array() *= r_uf_.array();
  l_uu.transpose().solveInPlace(n_sum);  // L^-T N
  n_sum.transposeInPlace();              // N L^-1 (N symmetric)
  l_uu.transpose().solveInPlace(n_sum);  // L^-T N L^-1
  Eigen::MatrixXd u_sum = n_sum;
  u_sum.noalias() += v * signal_var_.asDiagonal() * v.transpose();
  u_sum.array() *= 0.5 * r_uu_.array();
  se_input_gradient(v_sum, u_sum, x_scaled_, z_scaled_, inv_lengthscale_, gradient,
                    train_inducing_ ? gradient + NumParameters() - n_tail_ : nullptr);
  for (int i = 0; i < NumParameters(); ++i)
    if (!std::isfinite(gradient[i])) return false;
  return true;
}

}  // namespace hgp
