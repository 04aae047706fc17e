// gp_builder.hpp - turns training data and hyperparameters into the runtime's GP
// arrays (GpSpec): Cholesky factors and weights of the FITC or VFE predictive
// equations. With the training inputs as inducing points both equal the exact GP.
// Used by the trainer's exporter and by tests; Eigen only.
#pragma once

#include <string>
#include <vector>

#include "model_spec.hpp"

namespace hgp {

enum class SparseMethod {
  kFitc,  // Lambda = diag(K_ff - Q_ff) + noise: heteroscedastic, tighter away from Z
  kVfe,   // Lambda = noise I (Titsias): the predictive equations of the variational bound
};

// Hyperparameters of one output's SE-ARD kernel, in natural units.
struct GpHyper {
  std::vector<double> lengthscale;  // (n_in)
  double signal_var = 1;
  double noise_var = 1e-2;
};

struct GpBuildInput {
  int n_in = 0;
  int n_out = 0;
  int n_train = 0;                               // n
  const double* inputs = nullptr;                // (n_in x n) training inputs, column-major
  const double* targets = nullptr;               // (n x n_out) training targets, column-major
  std::vector<double> output_mean;               // (n_out) constant mean subtracted from targets
  std::vector<GpHyper> hyper;                    // (n_out)
  int n_inducing = 0;                            // m
  std::vector<std::vector<double>> inducing;     // (n_out) of (n_in x m); empty = use the training inputs
  SparseMethod method = SparseMethod::kFitc;
  double jitter = 1e-10;                         // relative to signal_var, added to K_uu's diagonal
};

// Fills *spec; returns false with a one-line reason if a factorisation fails even after
// jitter escalation (x10 up to 1e-4 relative), reporting escalations in *jitter_used.
bool build_gp_spec(const GpBuildInput& input, GpSpec* spec, std::string* error,
                   double* jitter_used = nullptr);

}  // namespace hgp
