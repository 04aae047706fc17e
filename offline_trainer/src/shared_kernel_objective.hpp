// shared_kernel_objective.hpp - the objective of several outputs of one GP trained
// together: one set of ARD lengthscales (and, sparse, one set of inducing inputs) shared
// by all of them, a signal and a noise variance per output. The value is the sum of the
// outputs' objectives (exact NLMLs or negative VFE bounds), so the gradient in a shared
// parameter is the sum of the outputs' gradients in it.
//
// Parameter vector for K outputs and D inputs:
//   p[0 .. D)                  log lengthscales, shared
//   p[D + 2k], p[D + 2k + 1]   log s_f^2 and log s_n^2 of output k
//   p[D + 2K ..)               the shared tail of the outputs' objectives (sparse: the
//                              inducing inputs, D x m column-major), if any
// Output k's own objective sees [p[0 .. D), p[D + 2k], p[D + 2k + 1], p[D + 2K ..)], the
// layout of gp_marginal_likelihood.hpp. With K = 1 the two layouts coincide, so a single
// output trained through this class is trained exactly as on its own.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "gp_marginal_likelihood.hpp"

namespace hgp {

class SharedKernelObjective final : public GpObjective {
 public:
  // outputs: one objective per output, over the same inputs (n_in of them) and with the
  // same number of parameters.
  SharedKernelObjective(int n_in, std::vector<std::unique_ptr<GpObjective>> outputs);

  int NumParameters() const override;
  // Sum of the outputs' values; false if any output fails.
  bool Evaluate(const double* params, double* value, double* gradient) override;

  int num_outputs() const { return static_cast<int>(outputs_.size()); }
  GpObjective& output(int k) { return *outputs_[size_t(k)]; }
  // Output k's value at the last successful Evaluate.
  double output_value(int k) const { return values_[size_t(k)]; }

  // Output k's parameters (output(k).NumParameters() of them) from the shared ones.
  Eigen::VectorXd output_params(const double* params, int k) const;
  // Adds output k's gradient (in its own layout) into the shared gradient.
  void add_output_gradient(int k, const double* output_gradient, double* gradient) const;

 private:
  int n_in_ = 0;
  int n_output_params_ = 0;  // each output's NumParameters()
  std::vector<std::unique_ptr<GpObjective>> outputs_;
  std::vector<double> values_;
  Eigen::VectorXd scratch_params_, scratch_gradient_;
};

// A start for every output from one start of a single output (D + 2 log-hyperparameters):
// its lengthscales, and its signal and noise variances for each of the K outputs.
Eigen::VectorXd broadcast_hyper_start(const Eigen::VectorXd& start, int n_in, int n_outputs);

}  // namespace hgp
