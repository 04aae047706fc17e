// kernel_path.cpp - one instruction-set path's table (compiled once per path).
#include "kernel_path.hpp"

#include "simd.hpp"

namespace hgp {
namespace HGP_ISA_NAMESPACE {

const KernelTable kTable = {simd::kPathName, gp_predict_kernel, gp_predict_shared_kernel,
                             gp_linearise_kernel, guard_fast_block, guard_exp2,
                             linearised_moments_kernel};

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
