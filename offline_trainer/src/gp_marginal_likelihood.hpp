// gp_marginal_likelihood.hpp - the exact GP's negative log marginal likelihood (NLML)
// and its analytic gradient in log-hyperparameters, for one output.
//
// Model: y = f(x) + e, f ~ GP(0, k), e ~ N(0, s_n^2 I), with the SE-ARD kernel
//   k(x, x') = s_f^2 exp(-0.5 sum_i ((x_i - x'_i) / l_i)^2).
// The GP is zero mean: the caller passes centred targets (the trainer subtracts the
// training mean of each output, the spec's output_mean, and scales by its std).
//
//   NLML = 0.5 y^T K^-1 y + 0.5 log|K| + 0.5 n log(2 pi),   K = K_f + s_n^2 I
//   dNLML/dtheta = 0.5 tr((K^-1 - a a^T) dK/dtheta),        a = K^-1 y
//
// Objectives are plain C++ (no Ceres) so tests can call them; the trainer wraps them in
// a ceres::FirstOrderFunction. Not thread-safe per object (each holds its workspace);
// use one object per thread.
#pragma once

#include <Eigen/Core>

namespace hgp {

// Parameter vector shared by the exact and the sparse objective (n_in = D):
//   p[0 .. D)      log lengthscales l_i, in the units of the objective's inputs
//   p[D]           log signal variance s_f^2
//   p[D + 1]       log noise variance s_n^2
//   p[D + 2 ..)    sparse only: inducing inputs, D x m column-major (column j = point j)
constexpr int kNumKernelScalars = 2;  // signal and noise after the D lengthscales
inline int log_signal_index(int n_in) { return n_in; }
inline int log_noise_index(int n_in) { return n_in + 1; }
inline int num_hyperparameters(int n_in) { return n_in + kNumKernelScalars; }
// The kernel's values from the log-hyperparameters above: 1 / l_i into inv_lengthscale
// (sized n_in), s_f^2 and s_n^2. False when one of them is not finite or a variance not > 0.
bool decode_kernel_parameters(const double* params, int n_in, Eigen::VectorXd* inv_lengthscale,
                              double* signal_var, double* noise_var);

// A smooth objective over the parameter vector above: a negative log marginal likelihood
// or its negative lower bound, to be minimised.
class GpObjective {
 public:
  virtual ~GpObjective() = default;
  virtual int NumParameters() const = 0;
  // *value = objective at params; gradient (NumParameters()) may be null. Returns false,
  // with *value untouched, when the parameters are not finite or a Cholesky fails even
  // after jitter escalation, so a line search backs off.
  virtual bool Evaluate(const double* params, double* value, double* gradient) = 0;

  // Cholesky retries with more jitter, summed over all calls (a health figure).
  long jitter_escalations() const { return jitter_escalations_; }
  // Jitter (relative to s_f^2) that the last successful evaluation needed.
  double last_jitter() const { return last_jitter_; }

 protected:
  long jitter_escalations_ = 0;
  double last_jitter_ = 0;
};

// Jitter ladder for Cholesky factorisations: first try base_jitter (relative to s_f^2;
// 0 allowed), then x10 steps from max(base_jitter, 1e-10) up to kMaxRelativeJitter.
constexpr double kMaxRelativeJitter = 1e-4;

class ExactGpNlml final : public GpObjective {
 public:
  // inputs: (n x D), row a = point a. targets: (n), already centred.
  ExactGpNlml(Eigen::MatrixXd inputs, Eigen::VectorXd targets);

  int NumParameters() const override { return num_hyperparameters(n_in_); }
  bool Evaluate(const double* params, double* value, double* gradient) override;

  // Predictive mean and variance of the latent f (add s_n^2 for a noisy observation) at
  // queries (q x D) under params. Returns false if the factorisation fails.
  bool Predict(const double* params, const Eigen::MatrixXd& queries, Eigen::VectorXd* mean,
               Eigen::VectorXd* latent_var);

 private:
  bool Factorise(const double* params);  // fills scaled_, k_f_, chol_, alpha_

  int n_ = 0, n_in_ = 0;
  Eigen::MatrixXd x_;            // (n x D)
  Eigen::VectorXd y_;            // (n)
  // Workspace, sized once.
  Eigen::VectorXd inv_lengthscale_;  // (D)
  Eigen::MatrixXd scaled_;       // (n x D) x / l
  Eigen::VectorXd sq_norm_;      // (n) |x_a / l|^2
  Eigen::MatrixXd k_f_;          // (n x n) noise-free kernel matrix
  Eigen::MatrixXd chol_;         // (n x n) lower Cholesky factor of K (+ jitter)
  Eigen::MatrixXd w_;            // (n x n) K^-1 - a a^T, then (K^-1 - a a^T) o K_f
  Eigen::MatrixXd w_scaled_;     // (n x D)
  Eigen::VectorXd alpha_;        // (n) K^-1 y
  double signal_var_ = 0, noise_var_ = 0;
};

// SE-ARD kernel matrix between the rows of a and b, both already divided by the
// lengthscales: out(i, j) = signal_var exp(-0.5 |a_i - b_j|^2). Squared distances are
// formed as |a|^2 + |b|^2 - 2 a b^T (one GEMM) and clamped at 0.
void se_kernel_scaled(const Eigen::MatrixXd& a_scaled, const Eigen::VectorXd& a_sq_norm,
                      const Eigen::MatrixXd& b_scaled, const Eigen::VectorXd& b_sq_norm,
                      double signal_var, Eigen::MatrixXd* out);

// Lower Cholesky factor of base + (diag_add + jitter * scale) I into *chol (the upper
// triangle is scratch). jitter climbs the ladder above from base_jitter; *jitter_used is
// the rung that worked; *escalations counts the retries. False if every rung fails.
bool cholesky_with_jitter(const Eigen::MatrixXd& base, double diag_add, double scale,
                          double base_jitter, Eigen::MatrixXd* chol, double* jitter_used,
                          long* escalations);

}  // namespace hgp
