#include "sparse_gp_trainer.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "numeric_constants.hpp"

namespace hgp {

void se_input_gradient(const Eigen::MatrixXd& v, const Eigen::MatrixXd& u, const Eigen::MatrixXd& x_scaled,
                       const Eigen::MatrixXd& z_scaled, const Eigen::VectorXd& inv_lengthscale,
                       double* lengthscale_gradient, double* inducing_gradient) {
  const int m = static_cast<int>(z_scaled.rows()), n_in = static_cast<int>(z_scaled.cols());
  // Contractions of V and U with the scaled inputs.
  const Eigen::VectorXd v_row = v.rowwise().sum();                // (m)
  const Eigen::VectorXd v_col = v.colwise().sum().transpose();    // (n)
  const Eigen::VectorXd u_row = u.rowwise().sum();                // (m)
  const Eigen::MatrixXd vx = v * x_scaled;                         // V X~ (m x D)
  const Eigen::MatrixXd uz = u * z_scaled;                         // U Z~ (m x D)
  for (int d = 0; d < n_in; ++d) {
    const auto z = z_scaled.col(d);
    const Eigen::VectorXd z2 = z.array().square();
    lengthscale_gradient[d] = z2.dot(v_row) + x_scaled.col(d).array().square().matrix().dot(v_col) -
                              2 * z.dot(vx.col(d)) + 2 * z2.dot(u_row) - 2 * z.dot(uz.col(d));
  }
  if (inducing_gradient == nullptr) return;
  for (int j = 0; j < m; ++j) {
    for (int d = 0; d < n_in; ++d) {
      const double zs = z_scaled(j, d);
      inducing_gradient[j * n_in + d] =
          -inv_lengthscale(d) * ((v_row(j) * zs - vx(j, d)) + 2 * (u_row(j) * zs - uz(j, d)));
    }
  }
}

VfeBound::VfeBound(Eigen::MatrixXd inputs, Eigen::VectorXd targets, Eigen::MatrixXd inducing,
                   bool train_inducing, double kuu_jitter)
    : n_(static_cast<int>(inputs.rows())),
      n_in_(static_cast<int>(inputs.cols())),
      m_(static_cast<int>(inducing.cols())),
      train_inducing_(train_inducing),
      base_jitter_(kuu_jitter),
      x_(std::move(inputs)),
      y_(std::move(targets)),
      inducing_(std::move(inducing)) {
  y_sq_ = y_.squaredNorm();
  inv_lengthscale_.resize(n_in_);
  x_scaled_.resize(n_, n_in_);
  z_scaled_.resize(m_, n_in_);
  k_uf_.resize(m_, n_);
  a_.resize(m_, n_);
  g_uf_.resize(m_, n_);
  k_uu_.resize(m_, m_);
  chol_uu_.resize(m_, m_);
  aat_.resize(m_, m_);
  chol_b_.resize(m_, m_);
  g_uu_.resize(m_, m_);
  m_by_m_.resize(m_, m_);
}

int VfeBound::NumParameters() const {
  return num_hyperparameters(n_in_) + (train_inducing_ ? n_in_ * m_ : 0);
}

bool VfeBound::Factorise(const double* params) {
  const int np = NumParameters();
  for (int i = 0; i < np; ++i)
    if (!std::isfinite(params[i])) return false;
  if (!decode_kernel_parameters(params, n_in_, &inv_lengthscale_, &signal_var_, &noise_var_)) return false;
  if (train_inducing_)
    inducing_ = Eigen::Map<const Eigen::MatrixXd>(params + num_hyperparameters(n_in_), n_in_, m_);

  x_scaled_.noalias() = x_ * inv_lengthscale_.asDiagonal();
  x_sq_ = x_scaled_.rowwise().squaredNorm();
  z_scaled_.noalias() = (inv_lengthscale_.asDiagonal() * inducing_).transpose();
  z_sq_ = z_scaled_.rowwise().squaredNorm();
  se_kernel_scaled(z_scaled_, z_sq_, x_scaled_, x_sq_, signal_var_, &k_uf_);
  se_kernel_scaled(z_scaled_, z_sq_, z_scaled_, z_sq_, signal_var_, &k_uu_);
  k_uu_.diagonal().setConstant(signal_var_);
  double jitter = 0;
  if (!cholesky_with_jitter(k_uu_, 0.0, signal_var_, base_jitter_, &chol_uu_, &jitter,
                            &jitter_escalations_))
    return false;
  last_jitter_ = jitter;
  jitter_abs_ = jitter * signal_var_;

  auto l_uu = chol_uu_.triangularView<Eigen::Lower>();
  a_ = k_uf_;
  l_uu.solveInPlace(a_);
  a_ /= std::sqrt(noise_var_);
  aat_.setZero();
  aat_.selfadjointView<Eigen::Lower>().rankUpdate(a_);
  aat_.triangularView<Eigen::StrictlyUpper>() = aat_.transpose();
  double unused_jitter = 0;
  long unused_escalations = 0;
  if (!cholesky_with_jitter(aat_, 1.0, 1.0, 0.0, &chol_b_, &unused_jitter, &unused_escalations))
    return false;
  c_ = a_ * y_;
  chol_b_.triangularView<Eigen::Lower>().solveInPlace(c_);
  c_ /= std::sqrt(noise_var_);
  return c_.allFinite();
}

bool VfeBound::Evaluate(const double* params, double* value, double* gradient) {
  if (!Factorise(params)) return false;
  const double n = n_, s = noise_var_, sf2 = signal_var_;
  const double trace_aat = aat_.trace();
  const double f_value = 0.5 * n * (kLog2Pi + std::log(s)) +
                         chol_b_.diagonal().array().log().sum() +
                         0.5 * (y_sq_ / s - c_.squaredNorm()) + 0.5 * (n * sf2 / s - trace_aat);
  if (!std::isfinite(f_value)) return false;
  *value = f_value;
  if (gradient == nullptr) return true;

  auto l_uu = chol_uu_.triangularView<Eigen::Lower>();
  auto l_b = chol_b_.triangularView<Eigen::Lower>();
  // v = L_uu^-T L_B^-T c = Sigma^-1 K_uf y / s; f = K_fu v is the fitted mean.
  Eigen::VectorXd v = c_;
  l_b.transpose().solveInPlace(v);
  l_uu.transpose().solveInPlace(v);
  const Eigen::VectorXd residual = y_ - k_uf_.transpose() * v;

  // B^-1 into m_by_m_.
  m_by_m_.setIdentity();
  l_b.solveInPlace(m_by_m_);
  l_b.transpose().solveInPlace(m_by_m_);
  const double trace_binv = m_by_m_.trace();

  // dF/dlog s (kernels fixed).
  gradient[log_noise_index(n_in_)] =
      -0.5 * residual.squaredNorm() / s + 0.5 * (n - m_ + trace_binv + trace_aat) - 0.5 * n * sf2 / s;

  // C = L_uu^-T (B^-1 - I) L_uu^-1 = Sigma^-1 - K_uu^-1 (m x m), formed from the factors.
  auto sandwich = [&](Eigen::MatrixXd* mat) {  // mat <- L_uu^-T mat L_uu^-1, mat symmetric
    l_uu.transpose().solveInPlace(*mat);
    mat->transposeInPlace();
    l_uu.transpose().solveInPlace(*mat);
  };
  m_by_m_.diagonal().array() -= 1.0;
  sandwich(&m_by_m_);
  // dF/dK_uf = (C K_uf - v r^T) / s: one m x m by m x n product.
  g_uf_.noalias() = (m_by_m_ / s) * k_uf_;
  g_uf_.noalias() -= (v / s) * residual.transpose();

  // dF/dK_uu = 0.5 (v v^T + C + L_uu^-T A A^T L_uu^-1).
  g_uu_ = aat_;
  sandwich(&g_uu_);
  g_uu_ += m_by_m_;
  g_uu_.noalias() += v * v.transpose();
  g_uu_ *= 0.5;

  // Both kernels are proportional to s_f^2 (the jitter too); diag K_ff enters via the trace.
  g_uf_.array() *= k_uf_.array();  // V = dF/dK_uf o K_uf
  g_uu_.array() *= k_uu_.array();  // U = dF/dK_uu o K_uu (jitter handled next)
  gradient[log_signal_index(n_in_)] = g_uf_.sum() + g_uu_.sum() +
                                      jitter_abs_ * (g_uu_.diagonal().array() / k_uu_.diagonal().array()).sum() +
                                      0.5 * n * sf2 / s;

  se_input_gradient(g_uf_, g_uu_, x_scaled_, z_scaled_, inv_lengthscale_, gradient,
                    train_inducing_ ? gradient + num_hyperparameters(n_in_) : nullptr);
  for (int i = 0; i < NumParameters(); ++i)
    if (!std::isfinite(gradient[i])) return false;
  return true;
}

bool VfeBound::Predict(const double* params, const Eigen::MatrixXd& queries,
                       Eigen::VectorXd* mean, Eigen::VectorXd* latent_var) {
  if (!Factorise(params)) return false;
  auto l_uu = chol_uu_.triangularView<Eigen::Lower>();
  auto l_b = chol_b_.triangularView<Eigen::Lower>();
  Eigen::VectorXd v = c_;
  l_b.transpose().solveInPlace(v);
  l_uu.transpose().solveInPlace(v);

  const Eigen::MatrixXd q_scaled = queries * inv_lengthscale_.asDiagonal();
  const Eigen::VectorXd q_sq = q_scaled.rowwise().squaredNorm();
  Eigen::MatrixXd k_uq;  // (m x q)
  se_kernel_scaled(z_scaled_, z_sq_, q_scaled, q_sq, signal_var_, &k_uq);
  *mean = k_uq.transpose() * v;
  l_uu.solveInPlace(k_uq);
  Eigen::ArrayXd var = signal_var_ - k_uq.colwise().squaredNorm().transpose().array();
  l_b.solveInPlace(k_uq);
  var += k_uq.colwise().squaredNorm().transpose().array();
  *latent_var = var.max(0.0).matrix();
  return true;
}

Eigen::MatrixXd kmeans_inducing(const Eigen::MatrixXd& inputs, int m, uint64_t seed,
                                int max_iterations) {
  const int n = static_cast<int>(inputs.rows()), d = static_cast<int>(inputs.cols());
  if (n <= m) return inputs.transpose();
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd centres(d, m);
  // k-means++ seeding: each next centre drawn with probability ~ squared distance.
  Eigen::VectorXd nearest(n);
  centres.col(0) = inputs.row(std::uniform_int_distribution<int>(0, n - 1)(rng)).transpose();
  nearest = (inputs.rowwise() - centres.col(0).transpose()).rowwise().squaredNorm();
  for (int j = 1; j < m; ++j) {
    const double total = nearest.sum();
    int pick = 0;
    if (total > 0) {
      double u = std::uniform_real_distribution<double>(0, total)(rng);
      for (pick = 0; pick < n - 1; ++pick) {
        u -= nearest(pick);
        if (u <= 0) break;
      }
    } else {
      pick = std::uniform_int_distribution<int>(0, n - 1)(rng);
    }
    centres.col(j) = inputs.row(pick).transpose();
    nearest = nearest.cwiseMin(
        (inputs.rowwise() - centres.col(j).transpose()).rowwise().squaredNorm());
  }

  std::vector<int> assignment(n, -1);
  Eigen::MatrixXd sums(d, m);
  Eigen::VectorXi counts(m);
  Eigen::MatrixXd cross(n, m);
  for (int iter = 0; iter < max_iterations; ++iter) {
    // Squared distances |x|^2 + |c|^2 - 2 x.c; the |x|^2 term does not change argmin.
    cross.noalias() = inputs * centres;
    const Eigen::RowVectorXd c_sq = centres.colwise().squaredNorm();
    bool changed = false;
    sums.setZero();
    counts.setZero();
    for (int a = 0; a < n; ++a) {
      Eigen::Index best = 0;
      (c_sq - 2 * cross.row(a)).minCoeff(&best);
      if (assignment[a] != best) changed = true;
      assignment[a] = static_cast<int>(best);
      sums.col(best) += inputs.row(a).transpose();
      ++counts(best);
    }
    for (int j = 0; j < m; ++j) {
      if (counts(j) > 0) {
        centres.col(j) = sums.col(j) / counts(j);
      } else {
        // Re-seed an empty cluster at the point farthest from its assigned centre.
        double worst = -1;
        int far = 0;
        for (int a = 0; a < n; ++a) {
          const double dist = (inputs.row(a).transpose() - centres.col(assignment[a])).squaredNorm();
          if (dist > worst) worst = dist, far = a;
        }
        centres.col(j) = inputs.row(far).transpose();
        assignment[far] = j;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return centres;
}

}  // namespace hgp
