// shared_kernel.hpp - GPs whose outputs share one kernel: the same ARD lengthscales and
// inducing inputs, their own signal and noise variances (hgp-train fit --shared-kernel).
//
// Output d's kernel is k_d = s_d c with one unit kernel c (s_d = signal_var[d]), so the
// UT expectation of the predictive variance over points x_p with weights w_p needs c at
// the points once for all outputs. With L_0 = chol_kuu of output 0, v_p = L_0^-1 c(x_p)
// and the per-output factors L_d (chol_kuu), L_B,d (chol_b) of the file (gp_predict.hpp):
//   L_d^-1 k_d(x_p) = T_d v_p,  T_d = s_d L_d^-1 L_0;   L_B,d^-1 L_d^-1 k_d(x_p) = U_d v_p,
//   U_d = L_B,d^-1 T_d (lower triangular, exact algebra for any factors, also where a
//   jitter escalation made L_d differ from sqrt(s_d / s_0) L_0), so
//   var_d(x_p) = s_d - |T_d v_p|^2 + |U_d v_p|^2 = s_d - v_p^T N_d v_p,
//   N_d = T_d^T T_d - U_d^T U_d, and
//   sum_p w_p var_d(x_p) = s_d sum_p w_p - tr(N_d G),  G = sum_p w_p v_p v_p^T:
// one triangular solve per point and one m x m Gram matrix for all outputs, then m^2
// per output, instead of two solves per point and output. The subtraction is the one
// the per-point form makes (s_d against |T_d v|^2 ~ s_d near the data); T_d and U_d come
// from triangular solves of well-conditioned ratios (T_d ~ sqrt(s_d s_0) I), so nothing
// larger than those terms cancels (tests/lib/test_shared_kernel.cpp: within 1e-12 of the
// per-point evaluation at and between the inducing points).
#pragma once

#include <cstddef>

#include "model_view.hpp"

namespace hgp {

// True when gp has >= 2 outputs and every output's lengthscales and inducing inputs equal
// output 0's bit for bit.
bool has_shared_kernel(const GpView& gp);

// Doubles of the derived arrays of a shared-kernel GP: signal_var[d] weights_d (m x n_out)
// and N_d (m x m x n_out).
size_t shared_kernel_doubles(const GpView& gp);

// Computes the derived arrays into memory (shared_kernel_doubles of it) and points gp's
// shared_* at them. False (gp unchanged) if a factor has a zero or non-finite diagonal.
// Allocates (Eigen): for model load only.
bool derive_shared_kernel(GpView* gp, double* memory);

}  // namespace hgp
