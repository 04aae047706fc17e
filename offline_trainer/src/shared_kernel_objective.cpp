#include "shared_kernel_objective.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace hgp {

SharedKernelObjective::SharedKernelObjective(int n_in, std::vector<std::unique_ptr<GpObjective>> outputs)
    : n_in_(n_in), outputs_(std::move(outputs)) {
  if (outputs_.empty()) throw std::invalid_argument("SharedKernelObjective: no outputs");
  n_output_params_ = outputs_.front()->NumParameters();
  for (const auto& o : outputs_)
    if (o->NumParameters() != n_output_params_)
      throw std::invalid_argument("SharedKernelObjective: outputs with different parameter counts");
  if (n_output_params_ < num_hyperparameters(n_in_))
    throw std::invalid_argument("SharedKernelObjective: fewer parameters than hyperparameters");
  values_.assign(outputs_.size(), 0.0);
  scratch_params_.resize(n_output_params_);
  scratch_gradient_.resize(n_output_params_);
}

int SharedKernelObjective::NumParameters() const {
  return n_output_params_ + kNumKernelScalars * (num_outputs() - 1);
}

Eigen::VectorXd SharedKernelObjective::output_params(const double* params, int k) const {
  const int own = n_in_ + kNumKernelScalars * k;
  const int tail = n_output_params_ - num_hyperparameters(n_in_);
  Eigen::VectorXd p(n_output_params_);
  p.head(n_in_) = Eigen::Map<const Eigen::VectorXd>(params, n_in_);
  p.segment(n_in_, kNumKernelScalars) = Eigen::Map<const Eigen::VectorXd>(params + own, kNumKernelScalars);
  p.tail(tail) = Eigen::Map<const Eigen::VectorXd>(params + NumParameters() - tail, tail);
  return p;
}

void SharedKernelObjective::add_output_gradient(int k, const double* output_gradient, double* gradient) const {
  const int own = n_in_ + kNumKernelScalars * k;
  const int tail = n_output_params_ - num_hyperparameters(n_in_);
  for (int i = 0; i < n_in_; ++i) gradient[i] += output_gradient[i];
  for (int i = 0; i < kNumKernelScalars; ++i) gradient[own + i] += output_gradient[n_in_ + i];
  const int tail_at = NumParameters() - tail;
  for (int i = 0; i < tail; ++i) gradient[tail_at + i] += output_gradient[num_hyperparameters(n_in_) + i];
}

bool SharedKernelObjective::Evaluate(const double* params, double* value, double* gradient) {
  if (gradient != nullptr) std::fill(gradient, gradient + NumParameters(), 0.0);
  double total = 0;
  bool ok = true;
  jitter_escalations_ = 0;
  last_jitter_ = 0;
  for (int k = 0; k < num_outputs() && ok; ++k) {
    scratch_params_ = output_params(params, k);
    double v = 0;
    ok = outputs_[size_t(k)]->Evaluate(scratch_params_.data(), &v,
                                       gradient != nullptr ? scratch_gradient_.data() : nullptr);
    if (!ok) break;
    values_[size_t(k)] = v;
    total += v;
    if (gradient != nullptr) add_output_gradient(k, scratch_gradient_.data(), gradient);
    last_jitter_ = std::max(last_jitter_, outputs_[size_t(k)]->last_jitter());
  }
  for (const auto& o : outputs_) jitter_escalations_ += o->jitter_escalations();
  if (!ok) return false;
  *value = total;
  return true;
}

Eigen::VectorXd broadcast_hyper_start(const Eigen::VectorXd& start, int n_in, int n_outputs) {
  Eigen::VectorXd p(n_in + kNumKernelScalars * n_outputs);
  p.head(n_in) = start.head(n_in);
  for (int k = 0; k < n_outputs; ++k)
    p.segment(n_in + kNumKernelScalars * k, kNumKernelScalars) = start.segment(n_in, kNumKernelScalars);
  return p;
}

}  // namespace hgp
