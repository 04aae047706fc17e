#include "gp_marginal_likelihood.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

#include "numeric_constants.hpp"

namespace hgp {
namespace {

bool all_finite(const double* p, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

}  // namespace

bool decode_kernel_parameters(const double* params, int n_in, Eigen::VectorXd* inv_lengthscale,
                              double* signal_var, double* noise_var) {
  for (int i = 0; i < n_in; ++i) (*inv_lengthscale)(i) = std::exp(-params[i]);
  *signal_var = std::exp(params[log_signal_index(n_in)]);
  *noise_var = std::exp(params[log_noise_index(n_in)]);
  return inv_lengthscale->allFinite() && *signal_var > 0 && *noise_var > 0 && std::isfinite(*signal_var) &&
         std::isfinite(*noise_var);
}

void se_kernel_scaled(const Eigen::MatrixXd& a_scaled, const Eigen::VectorXd& a_sq_norm,
                      const Eigen::MatrixXd& b_scaled, const Eigen::VectorXd& b_sq_norm,
                      double signal_var, Eigen::MatrixXd* out) {
  out->resize(a_scaled.rows(), b_scaled.rows());
  out->noalias() = a_scaled * b_scaled.transpose();
  // -0.5 * max(|a|^2 + |b|^2 - 2 a.b, 0) = min(a.b - 0.5|a|^2 - 0.5|b|^2, 0)
  const Eigen::ArrayXd half_a = 0.5 * a_sq_norm.array();
  for (Eigen::Index j = 0; j < out->cols(); ++j) {
    auto col = out->col(j).array();
    col = signal_var * (col - half_a - 0.5 * b_sq_norm(j)).min(0.0).exp();
  }
}

bool cholesky_with_jitter(const Eigen::MatrixXd& base, double diag_add, double scale,
                          double base_jitter, Eigen::MatrixXd* chol, double* jitter_used,
                          long* escalations) {
  double jitter = base_jitter;
  for (;;) {
    *chol = base;
    chol->diagonal().array() += diag_add + jitter * scale;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(*chol);
    // LLT rejects non-positive pivots but lets NaN through: check the diagonal too.
    if (llt.info() == Eigen::Success && chol->diagonal().allFinite()) {
      *jitter_used = jitter;
      return true;
    }
    double next = jitter < 1e-10 ? 1e-10 : jitter * 10;
    if (next > kMaxRelativeJitter * (1 + 1e-12)) return false;
    jitter = next;
    ++*escalations;
  }
}

ExactGpNlml::ExactGpNlml(Eigen::MatrixXd inputs, Eigen::VectorXd targets)
    : n_(static_cast<int>(inputs.rows())),
      n_in_(static_cast<int>(inputs.cols())),
      x_(std::move(inputs)),
      y_(std::move(targets)) {
  inv_lengthscale_.resize(n_in_);
  scaled_.resize(n_, n_in_);
  sq_norm_.resize(n_);
  k_f_.resize(n_, n_);
  chol_.resize(n_, n_);
  w_.resize(n_, n_);
  w_scaled_.resize(n_, n_in_);
  alpha_.resize(n_);
}

bool ExactGpNlml::Factorise(const double* params) {
  if (!all_finite(params, NumParameters())) return false;
  if (!decode_kernel_parameters(params, n_in_, &inv_lengthscale_, &signal_var_, &noise_var_)) return false;

  scaled_.noalias() = x_ * inv_lengthscale_.asDiagonal();
  sq_norm_ = scaled_.rowwise().squaredNorm();
  se_kernel_scaled(scaled_, sq_norm_, scaled_, sq_norm_, signal_var_, &k_f_);
  k_f_.diagonal().setConstant(signal_var_);
  // The noise already regularises K; jitter only when even that is not enough.
  if (!cholesky_with_jitter(k_f_, noise_var_, signal_var_, 0.0, &chol_, &last_jitter_,
                            &jitter_escalations_))
    return false;
  alpha_ = chol_.triangularView<Eigen::Lower>().solve(y_);
  chol_.triangularView<Eigen::Lower>().transpose().solveInPlace(alpha_);
  return alpha_.allFinite();
}

bool ExactGpNlml::Evaluate(const double* params, double* value, double* gradient) {
  if (!Factorise(params)) return false;
  const double log_det = 2 * chol_.diagonal().array().log().sum();
  const double nlml = 0.5 * y_.dot(alpha_) + 0.5 * log_det + 0.5 * n_ * kLog2Pi;
  if (!std::isfinite(nlml)) return false;
  *value = nlml;
  if (gradient == nullptr) return true;

  // W = K^-1 - a a^T, reusing the factor: K^-1 = L^-T L^-1.
  w_.setIdentity();
  chol_.triangularView<Eigen::Lower>().solveInPlace(w_);
  chol_.triangularView<Eigen::Lower>().transpose().solveInPlace(w_);
  w_.noalias() -= alpha_ * alpha_.transpose();

  gradient[log_noise_index(n_in_)] = 0.5 * noise_var_ * w_.trace();
  // dK/dlog s_f^2 = K_f and dK/dlog l_i = K_f o D_i, D_i(a,b) = ((x_ai - x_bi) / l_i)^2:
  // with V = W o K_f everything is a contraction of V.
  w_.array() *= k_f_.array();
  gradient[log_signal_index(n_in_)] = 0.5 * w_.sum();
  // 0.5 sum_ab V_ab (s_ai - s_bi)^2 = sum_a s_ai^2 r_a - (S^T V S)_ii, r = V 1 (V symmetric).
  const Eigen::VectorXd row_sum = w_.rowwise().sum();
  w_scaled_.noalias() = w_ * scaled_;
  for (int i = 0; i < n_in_; ++i) {
    gradient[i] = scaled_.col(i).array().square().matrix().dot(row_sum) -
                  scaled_.col(i).dot(w_scaled_.col(i));
  }
  return all_finite(gradient, NumParameters());
}

bool ExactGpNlml::Predict(const double* params, const Eigen::MatrixXd& queries,
                          Eigen::VectorXd* mean, Eigen::VectorXd* latent_var) {
  if (!Factorise(params)) return false;
  const Eigen::MatrixXd q_scaled = queries * inv_lengthscale_.asDiagonal();
  const Eigen::VectorXd q_sq = q_scaled.rowwise().squaredNorm();
  Eigen::MatrixXd k_fq;  // (n x q)
  se_kernel_scaled(scaled_, sq_norm_, q_scaled, q_sq, signal_var_, &k_fq);
  *mean = k_fq.transpose() * alpha_;
  chol_.triangularView<Eigen::Lower>().solveInPlace(k_fq);
  *latent_var = (signal_var_ - k_fq.colwise().squaredNorm().array()).max(0.0).matrix().transpose();
  return true;
}

}  // namespace hgp
