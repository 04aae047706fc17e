#include "shared_kernel_objective.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace hgp {
namespace {

int parameters_of(const std::vector<std::unique_ptr<GpObjective>>& outputs) {
  if (outputs.empty()) throw std::invalid_argument("SharedKernelSum: no outputs");
  return outputs.front()->NumParameters();
}

}  // namespace

SharedKernelObjective::SharedKernelObjective(int n_in, int n_outputs, int n_tail)
    : n_in_(n_in), n_outputs_(n_outputs), n_tail_(n_tail) {
  if (n_in < 0 || n_outputs < 1 || n_tail < 0)
    throw std::invalid_argument("SharedKernelObjective: bad sizes");
}

int SharedKernelObjective::NumParameters() const { return n_in_ + kNumKernelScalars * n_outputs_ + n_tail_; }

Eigen::VectorXd SharedKernelObjective::output_params(const double* params, int k) const {
  const int own = n_in_ + kNumKernelScalars * k;
  Eigen::VectorXd p(num_hyperparameters(n_in_) + n_tail_);
  p.head(n_in_) = Eigen::Map<const Eigen::VectorXd>(params, n_in_);
  p.segment(n_in_, kNumKernelScalars) = Eigen::Map<const Eigen::VectorXd>(params + own, kNumKernelScalars);
  p.tail(n_tail_) = Eigen::Map<const Eigen::VectorXd>(params + NumParameters() - n_tail_, n_tail_);
  return p;
}

void SharedKernelObjective::add_output_gradient(int k, const double* output_gradient, double* gradient) const {
  const int own = n_in_ + kNumKernelScalars * k, tail_at = NumParameters() - n_tail_;
  for (int i = 0; i < n_in_; ++i) gradient[i] += output_gradient[i];
  for (int i = 0; i < kNumKernelScalars; ++i) gradient[own + i] += output_gradient[n_in_ + i];
  for (int i = 0; i < n_tail_; ++i) gradient[tail_at + i] += output_gradient[num_hyperparameters(n_in_) + i];
}

SharedKernelSum::SharedKernelSum(int n_in, std::vector<std::unique_ptr<GpObjective>> outputs)
    : SharedKernelObjective(n_in, static_cast<int>(outputs.size()),
                            parameters_of(outputs) - num_hyperparameters(n_in)),
      outputs_(std::move(outputs)) {
  const int own = num_hyperparameters(n_in_) + n_tail_;
  for (const auto& o : outputs_)
    if (o->NumParameters() != own)
      throw std::invalid_argument("SharedKernelSum: outputs with different parameter counts");
  values_.assign(outputs_.size(), 0.0);
  scratch_params_.resize(own);
  scratch_gradient_.resize(own);
}

bool SharedKernelSum::Evaluate(const double* params, double* value, double* gradient) {
  if (gradient != nullptr) std::fill(gradient, gradient + NumParameters(), 0.0);
  double total = 0;
  bool ok = true;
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
  jitter_escalations_ = 0;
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
