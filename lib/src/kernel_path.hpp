// kernel_path.hpp - the kernels of one instruction-set path (HGP_ISA_NAMESPACE), as the
// per-path sources define them; kernel_path.cpp collects them into the path's table.
#pragma once

#include "kernel_table.hpp"

#ifndef HGP_ISA_NAMESPACE
#error "kernel_path.hpp is for the per-instruction-set kernel sources (HGP_ISA_NAMESPACE unset)"
#endif

namespace hgp {
namespace HGP_ISA_NAMESPACE {

void gp_predict_kernel(const GpView& gp, const double* queries, int n_points, int padded, int pairs,
                       bool include_noise, double* mean, double* variance, int n_variance_points,
                       const GpPredictArrays& scratch);
void gp_predict_shared_kernel(const GpView& gp, const double* queries, int n_points, int padded,
                              int pairs, const double* weights, int n_variance_points, bool include_noise,
                              double* mean, double* expected_variance, const GpPredictArrays& scratch);
void gp_linearise_kernel(const GpView& gp, const double* query, bool include_noise, double* mean,
                         double* jacobian, int jacobian_stride, double* variance,
                         const GpLineariseArrays& scratch);
void guard_fast_block(const SvmView& svm, const GuardFastBlock& block, const double* points, int count);
void guard_exp2(const double* arguments, double* values, int n);
void linearised_moments_kernel(int n, int d, bool adds_state, const double* mu, const double* factor,
                               const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                               double* cov);

extern const KernelTable kTable;

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
