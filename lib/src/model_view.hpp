// model_view.hpp - the loaded model as the runtime's algorithms see it: sizes and
// pointers into one immutable buffer (the validated file, 64-byte-aligned arrays).
// The layouts are those of model_spec.hpp (column-major, shapes in comments).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hgp {

struct GpView {
  int32_t n_in = 0, n_out = 0, n_inducing = 0;
  const double* output_mean = nullptr;  // (n_out)
  const double* lengthscale = nullptr;  // (n_in x n_out)
  const double* signal_var = nullptr;   // (n_out)
  const double* noise_var = nullptr;    // (n_out)
  const double* inducing = nullptr;     // (n_in x m x n_out)
  const double* weights = nullptr;      // (m x n_out)
  const double* chol_kuu = nullptr;     // (m x m x n_out) lower
  const double* chol_b = nullptr;       // (m x m x n_out) lower
  // Derived at load for every GP (gp_predict.hpp, gp_linearise): output d's inducing inputs
  // by coordinate, row i holding coordinate i of every inducing point, zero-padded to M = m
  // rounded up to 8:
  const double* inducing_by_input = nullptr;      // (M x n_in x n_out)
  // 1 / lengthscale of output d at [d N + i], N = n_in rounded up to 8 (zeros after n_in):
  const double* inverse_lengthscale_by_output = nullptr;  // (N x n_out)
  // and, for m <= kFactorsByOutputMaxInducing, the two factors' lower triangles with the
  // outputs interleaved (one vector of outputs per entry), P = n_out rounded up to 8:
  //   factors_by_output[((f T + i (i + 1) / 2 + j) P + d] = L_f(i, j) of output d, j <= i,
  //   f = 0 chol_kuu, 1 chol_b, T = m (m + 1) / 2; the padding outputs an identity factor;
  //   inverse_diagonal_by_output[(f m + i) P + d] = 1 / L_f(i, i) of output d.
  const double* factors_by_output = nullptr;      // (2 T x P)
  const double* inverse_diagonal_by_output = nullptr;  // (2 m x P)
  // Derived at load when the outputs share one kernel (shared_kernel.hpp), else nullptr:
  const double* shared_scaled_weights = nullptr;  // (m x n_out) signal_var[d] weights_d
  const double* shared_variance_form = nullptr;   // (m x m x n_out) N_d
};

// The guard fast path's per-guard tables (svm_guard.hpp, guard_fast_tables).
struct GuardFastTables {
  const double* sv_scaled_norm = nullptr;  // (n_sv) -c |v|^2, c = gamma log2(e)
  const double* alpha = nullptr;           // (n_pairs) bound coefficients
  const double* beta = nullptr;            // (n_pairs)
  double sv_max = 0, c = 0, norm_factor = 0;
  bool usable = false;                     // false: gamma or an SV out of the fast path's range
};

struct SvmView {
  int32_t n_in = 0, n_sv = 0, n_class = 0;
  double gamma = 0;
  const double* input_mean = nullptr;       // (n_in)
  const double* input_std = nullptr;        // (n_in)
  const int32_t* labels = nullptr;          // (n_class)
  const int32_t* n_sv_per_class = nullptr;  // (n_class)
  const int32_t* sv_start = nullptr;        // (n_class) first SV of each class (derived at load)
  // n_class == 1 (one mode seen as next mode): n_sv == 0, the guard always predicts labels[0].
  const double* support_vectors = nullptr;  // (n_sv x n_in)
  const double* sv_coef = nullptr;          // (n_sv x (n_class - 1))
  const double* rho = nullptr;              // (n_class (n_class - 1) / 2)
  GuardFastTables fast_tables;              // derived at load (sv_scaled_norm nullptr: not derived)
};

struct ModelView {
  int32_t n_x = 0, n_u = 0, n_modes = 0, n_transitions = 0;
  const GpView* mode_gp = nullptr;          // (n_modes)
  const GpView* reset_gp = nullptr;         // (n_transitions)
  const int32_t* transition_from = nullptr; // (n_transitions)
  const int32_t* transition_to = nullptr;   // (n_transitions)
  const int32_t* transition_count = nullptr;// (n_transitions)
  const int32_t* transition_index = nullptr;// [from * n_modes + to]: transition index or -1 (derived at load)
  const int32_t* mode_points = nullptr;     // (n_modes)
  const double* initial_mode_prob = nullptr;// (n_modes)
  SvmView guard;
  const char* name = "";                    // NUL-terminated
  const char* provenance = "";
  const char* state_names = "";             // '\n'-joined, may be empty
  const char* action_names = "";
  uint32_t checksum = 0;                    // CRC32 of the whole file
  uint64_t file_bytes = 0;
  int32_t max_inducing = 0;
};

}  // namespace hgp
