// sparse_gp_trainer.hpp - the sparse GP objective for modes with more than M points:
// Titsias' variational free energy (VFE), its analytic gradient in the log-hyperparameters
// and the inducing inputs, and the k-means initialisation of the inducing inputs.
// The trainer (gp_trainer.hpp) minimises it with Ceres, jointly over both.
//
// Why VFE and not FITC. The VFE objective is a lower bound on the exact log marginal
// likelihood, so optimising the inducing inputs can only move it towards the exact GP:
// it cannot "explain" data with a small noise and input-dependent FITC variance, and
// more inducing points never make it worse. FITC's objective is not a bound; it is
// known to underestimate the noise and overfit the inducing inputs (Bauer, van der Wilk
// and Rasmussen, NeurIPS 2016), the wrong direction for docs/DESIGN.md §4's lesson that the
// predictive variance must carry the learned noise. The price: VFE tends to overestimate
// the noise a little when M is too small, which errs on the calibrated side. Export uses
// the VFE predictive equations (hgp::SparseMethod::kVfe), so the runtime predicts with
// exactly the model that was trained.
//
// Negative bound (to minimise), Q = K_fu K_uu^-1 K_uf, s = s_n^2:
//   F = -log N(y | 0, Q + s I) + tr(K_ff - Q) / (2 s)
// computed stably through L_uu = chol(K_uu), A = L_uu^-1 K_uf / sqrt(s),
// B = I + A A^T = L_B L_B^T, c = L_B^-1 A y / sqrt(s):
//   F = 0.5 n log(2 pi s) + sum log diag L_B + 0.5 (|y|^2 / s - |c|^2)
//       + 0.5 (n s_f^2 / s - tr(A A^T))
// K_uu carries a jitter of kuu_jitter * s_f^2 (default 1e-6, escalated if needed).
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "gp_marginal_likelihood.hpp"

namespace hgp {

class VfeBound final : public GpObjective {
 public:
  // inputs: (n x D), row a = point a; targets: (n), centred. inducing: (D x m), column j
  // = inducing point j, the initial value (and the fixed value when !train_inducing).
  // train_inducing = true: parameters are the D + 2 hyperparameters then the D x m
  // inducing inputs (column-major); false: only the hyperparameters.
  VfeBound(Eigen::MatrixXd inputs, Eigen::VectorXd targets, Eigen::MatrixXd inducing,
           bool train_inducing, double kuu_jitter = 1e-6);

  int NumParameters() const override;
  bool Evaluate(const double* params, double* value, double* gradient) override;

  // Inducing inputs (D x m): the fixed ones, or those of the last evaluated params.
  const Eigen::MatrixXd& inducing() const { return inducing_; }
  int num_inducing() const { return m_; }

  // VFE predictive mean and latent variance at queries (q x D) under params (add s_n^2
  // for a noisy observation):  mean = k_*u v,
  //   var = s_f^2 - |L_uu^-1 k_u*|^2 + |L_B^-1 L_uu^-1 k_u*|^2.
  bool Predict(const double* params, const Eigen::MatrixXd& queries, Eigen::VectorXd* mean,
               Eigen::VectorXd* latent_var);

 private:
  bool Factorise(const double* params);

  int n_ = 0, n_in_ = 0, m_ = 0;
  bool train_inducing_ = false;
  double base_jitter_ = 1e-6;
  Eigen::MatrixXd x_;               // (n x D)
  Eigen::VectorXd y_;               // (n)
  double y_sq_ = 0;                 // |y|^2
  Eigen::MatrixXd inducing_;        // (D x m)
  // Workspace.
  Eigen::VectorXd inv_lengthscale_; // (D)
  Eigen::MatrixXd x_scaled_;        // (n x D)
  Eigen::VectorXd x_sq_;            // (n)
  Eigen::MatrixXd z_scaled_;        // (m x D)
  Eigen::VectorXd z_sq_;            // (m)
  Eigen::MatrixXd k_uf_;            // (m x n)
  Eigen::MatrixXd k_uu_;            // (m x m) without jitter
  Eigen::MatrixXd chol_uu_;         // (m x m) lower
  Eigen::MatrixXd a_;               // (m x n) L_uu^-1 K_uf / sqrt(s)
  Eigen::MatrixXd aat_;             // (m x m) A A^T
  Eigen::MatrixXd chol_b_;          // (m x m) lower
  Eigen::VectorXd c_;               // (m)
  Eigen::MatrixXd g_uu_;            // (m x m) dF/dK_uu
  Eigen::MatrixXd g_uf_;            // (m x n) dF/dK_uf
  Eigen::MatrixXd m_by_m_;          // (m x m) scratch
  double signal_var_ = 0, noise_var_ = 0, jitter_abs_ = 0;
};

// The gradient of a VFE bound F in the log lengthscales and the inducing inputs, from
// V = dF/dK_uf o K_uf (m x n) and U = dF/dK_uu o K_uu (m x m), both linear in F: the
// scaled inputs X~ = X / l (n x D) and Z~ = Z^T / l (m x D) carry the rest. Writes
// lengthscale_gradient[0, D) and, if not null, inducing_gradient (D x m column-major).
void se_input_gradient(const Eigen::MatrixXd& v, const Eigen::MatrixXd& u, const Eigen::MatrixXd& x_scaled,
                       const Eigen::MatrixXd& z_scaled, const Eigen::VectorXd& inv_lengthscale,
                       double* lengthscale_gradient, double* inducing_gradient);

// M inducing inputs (D x m) for inputs (n x D) by k-means++ seeding and Lloyd
// iterations; a cluster left empty is re-seeded at the point farthest from its centre.
// With n <= m returns the inputs themselves (transposed). Deterministic for a seed.
Eigen::MatrixXd kmeans_inducing(const Eigen::MatrixXd& inputs, int m, uint64_t seed,
                                int max_iterations = 25);

}  // namespace hgp
