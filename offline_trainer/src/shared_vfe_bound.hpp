// shared_vfe_bound.hpp - the VFE bounds (sparse_gp_trainer.hpp) of K outputs on one shared
// kernel, from one factorisation of it, in the layout of shared_kernel_objective.hpp.
//
// With the lengthscales and the inducing inputs shared, output k's kernels are its s_f^2
// (a_k) times shared correlation matrices: K_uu = a_k R_uu, K_uf = a_k R_uf, and the K_uu
// jitter is relative to a_k. So with L = chol(R_uu + jitter I) and A~ = L^-1 R_uf, output
// k's A = sqrt(b_k) A~ with b_k = a_k / s_k (s_k = s_n^2), and B = I + b_k P, P = A~ A~^T.
// The n m^2 work (A~, P, and the gradient's m x n products) is done once; per output there
// is an m x m Cholesky of B and m x K or n x K products:
//   F_k = 0.5 n log(2 pi s_k) + sum log diag L_B + 0.5 (|y_k|^2 / s_k - |c_k|^2)
//         + 0.5 b_k (n - tr P),   c_k = sqrt(a_k) / s_k L_B^-1 A~ y_k.
// The gradient is VfeBound's, summed: V = sum_k dF_k/dK_uf o K_uf and U likewise are
// linear in F, so the lengthscale and inducing gradients take one contraction of each.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "shared_kernel_objective.hpp"

namespace hgp {

class SharedVfeBound final : public SharedKernelObjective {
 public:
  // inputs: (n x D), row a = point a; targets: (n x K), column k centred output k;
  // inducing: (D x m), the initial value (and the fixed value when !train_inducing).
  SharedVfeBound(Eigen::MatrixXd inputs, Eigen::MatrixXd targets, Eigen::MatrixXd inducing,
                 bool train_inducing, double kuu_jitter = 1e-6);

  bool Evaluate(const double* params, double* value, double* gradient) override;

  double output_value(int k) const override { return values_(k); }
  double output_jitter(int) const override { return last_jitter_; }
  long output_jitter_escalations(int) const override { return jitter_escalations_; }

 private:
  bool Factorise(const double* params);

  int n_ = 0, m_ = 0;
  bool train_inducing_ = false;
  double base_jitter_ = 1e-6;
  Eigen::MatrixXd x_;                  // (n x D)
  Eigen::MatrixXd y_;                  // (n x K)
  Eigen::VectorXd y_sq_;               // (K) |y_k|^2
  Eigen::MatrixXd inducing_;           // (D x m)
  // Workspace.
  Eigen::VectorXd inv_lengthscale_;    // (D)
  Eigen::VectorXd signal_var_, noise_var_;  // (K) a_k, s_k
  Eigen::MatrixXd x_scaled_;           // (n x D)
  Eigen::MatrixXd z_scaled_;           // (m x D)
  Eigen::MatrixXd r_uf_;               // (m x n) correlations, s_f^2 = 1
  Eigen::MatrixXd r_uu_;               // (m x m) without jitter
  Eigen::MatrixXd chol_uu_;            // (m x m) L, lower
  Eigen::MatrixXd a_tilde_;            // (m x n) L^-1 R_uf
  Eigen::MatrixXd p_;                  // (m x m) A~ A~^T
  std::vector<Eigen::MatrixXd> chol_b_;  // (K) of (m x m) lower
  Eigen::MatrixXd c_;                  // (m x K)
  Eigen::VectorXd values_;             // (K) F_k
};

}  // namespace hgp
