// shared_kernel_objective.hpp - the objective of several outputs of one GP trained
// together: one set of ARD lengthscales (and, sparse, one set of inducing inputs) shared
// by all of them, a signal and a noise variance per output. The value is the sum of the
// outputs' objectives (exact NLMLs or negative VFE bounds), so the gradient in a shared
// parameter is the sum of the outputs' gradients in it.
//
// Parameter vector for K outputs and D inputs:
//   p[0 .. D)                  log lengthscales, shared
//   p[D + 2k], p[D + 2k + 1]   log s_f^2 and log s_n^2 of output k
//   p[D + 2K ..)               the shared tail (sparse, trained inducing inputs: D x m
//                              column-major), if any
// Output k on its own sees [p[0 .. D), p[D + 2k], p[D + 2k + 1], p[D + 2K ..)], the
// layout of gp_marginal_likelihood.hpp. With K = 1 the two layouts coincide.
//
// Two implementations: SharedKernelSum adds up one objective per output (any objective;
// with K = 1 it is that output's objective bit for bit), SharedVfeBound
// (shared_vfe_bound.hpp) computes the VFE bounds of all outputs from one factorisation of
// the shared kernel.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "gp_marginal_likelihood.hpp"

namespace hgp {

class SharedKernelObjective : public GpObjective {
 public:
  // n_tail: parameters after the K outputs' variances (0, or D x m inducing inputs).
  SharedKernelObjective(int n_in, int n_outputs, int n_tail);

  int NumParameters() const final;
  int num_outputs() const { return n_outputs_; }

  // Output k's parameters (D + 2 + n_tail of them) from the shared ones.
  Eigen::VectorXd output_params(const double* params, int k) const;
  // Adds a gradient in output k's own layout into the shared gradient.
  void add_output_gradient(int k, const double* output_gradient, double* gradient) const;

  // At the last successful Evaluate: output k's value, the jitter (relative to its s_f^2)
  // its K_uu or K needed, and the Cholesky retries made for it so far.
  virtual double output_value(int k) const = 0;
  virtual double output_jitter(int k) const = 0;
  virtual long output_jitter_escalations(int k) const = 0;

 protected:
  int n_in_ = 0, n_outputs_ = 0, n_tail_ = 0;
};

class SharedKernelSum final : public SharedKernelObjective {
 public:
  // outputs: one objective per output over the same inputs (n_in of them), all with the
  // same number of parameters.
  SharedKernelSum(int n_in, std::vector<std::unique_ptr<GpObjective>> outputs);

  // Sum of the outputs' values; false if any output fails.
  bool Evaluate(const double* params, double* value, double* gradient) override;

  double output_value(int k) const override { return values_[size_t(k)]; }
  double output_jitter(int k) const override { return outputs_[size_t(k)]->last_jitter(); }
  long output_jitter_escalations(int k) const override { return outputs_[size_t(k)]->jitter_escalations(); }

 private:
  std::vector<std::unique_ptr<GpObjective>> outputs_;
  std::vector<double> values_;
  Eigen::VectorXd scratch_params_, scratch_gradient_;
};

// A start for every output from one start of a single output (D + 2 log-hyperparameters):
// its lengthscales, and its signal and noise variances for each of the K outputs.
Eigen::VectorXd broadcast_hyper_start(const Eigen::VectorXd& start, int n_in, int n_outputs);

}  // namespace hgp
