// model_spec.hpp - a hybrid GP model as plain C++ values, the input of the model
// writer. The trainer fills one of these; tests build synthetic ones by hand.
// Not part of the C API (it uses the STL); the runtime itself never sees it.
//
// All matrices are stored column-major (like Eigen's default); shapes are given as
// (rows x cols). "in" is the GP input dimension n_x + n_u, "out" the output dimension n_x.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hgp {

// One multi-output GP with independent outputs, SE-ARD kernel, constant mean, in the
// sparse form of the runtime (FITC/VFE predictive equations; an exact GP is the case
// whose inducing points are its training inputs):
//   mean_d(x)  = output_mean[d] + k_d(x)^T weights_d
//   var_d(x)   = signal_var[d] - |L_uu,d^-1 k_d(x)|^2 + |L_B,d^-1 L_uu,d^-1 k_d(x)|^2
//                (+ noise_var[d] for the noisy prediction)
//   k_d(x)_j   = signal_var[d] * exp(-0.5 * sum_i ((x_i - z_dj,i) / lengthscale_d,i)^2)
struct GpSpec {
  int32_t n_in = 0;
  int32_t n_out = 0;
  int32_t n_inducing = 0;               // m
  std::vector<double> output_mean;      // (n_out)
  std::vector<double> lengthscale;      // (n_in x n_out): column d = output d's lengthscales
  std::vector<double> signal_var;       // (n_out)
  std::vector<double> noise_var;        // (n_out)
  std::vector<double> inducing;         // (n_in x m x n_out): output d's inducing points, one per column
  std::vector<double> weights;          // (m x n_out)
  std::vector<double> chol_kuu;         // (m x m x n_out): lower Cholesky factor of K_uu (+jitter)
  std::vector<double> chol_b;           // (m x m x n_out): lower Cholesky factor of B = I + L_uu^-1 K_uf Lambda^-1 K_fu L_uu^-T
};

// The guard: a libsvm C-SVC with RBF kernel, flattened. Inputs are standardised as
// (xu_i - input_mean_i) / input_std_i before the kernel, exactly as at training.
struct SvmSpec {
  int32_t n_in = 0;
  int32_t n_sv = 0;                     // l
  int32_t n_class = 0;                  // nr_class
  double gamma = 0;
  std::vector<double> input_mean;       // (n_in)
  std::vector<double> input_std;        // (n_in)
  std::vector<int32_t> labels;          // (n_class) libsvm's label order; label = mode index
  std::vector<int32_t> n_sv_per_class;  // (n_class) libsvm's nSV
  std::vector<double> support_vectors;  // (n_sv x n_in): row s = support vector s, libsvm order
  std::vector<double> sv_coef;          // (n_sv x (n_class - 1)): libsvm's sv_coef[k][s] at (s, k)
  std::vector<double> rho;              // (n_class (n_class - 1) / 2)
};

struct TransitionSpec {
  int32_t from = 0;
  int32_t to = 0;
  int32_t count = 0;                    // training pairs with z_t = from, z_t+1 = to
  GpSpec reset;                         // (x_t, u_t) -> x_t+1, absolute next state
};

struct ModelSpec {
  int32_t n_x = 0;
  int32_t n_u = 0;
  std::string name;                     // short model name (<= 63 bytes)
  std::string provenance;               // free text: data, options, trainer version, date
  std::vector<std::string> state_names; // (n_x), may be empty
  std::vector<std::string> action_names;// (n_u), may be empty
  std::vector<GpSpec> mode_gp;          // (n_modes): (x_t, u_t) -> x_t+1 - x_t
  std::vector<int32_t> mode_points;     // (n_modes) training points per mode (informational)
  std::vector<double> initial_mode_prob;// (n_modes) p(z_0) for requests with mode -1
  std::vector<TransitionSpec> transitions;
  SvmSpec guard;
};

// Serialises a model to the v1 file format (docs/MODEL_FORMAT.md). Returns false and
// a one-line reason when the spec is inconsistent (sizes, NaN, references).
bool write_model(const ModelSpec& spec, std::vector<uint8_t>* bytes, std::string* error);
bool save_model(const ModelSpec& spec, const std::string& path, std::string* error);

}  // namespace hgp
