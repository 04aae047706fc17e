// linearised_kernels.cpp - the first-order moments of linearised_propagation.hpp, compiled
// once per instruction-set path (kernel_table.hpp): the outputs padded to whole vectors so
// that every loop runs at the path's width without alias checks or scalar tails. The
// operations per entry are linearised_moments' (a sum in ascending index, no contraction),
// so every path gives the same bits.
#include <cstddef>

#include "kernel_path.hpp"
#include "padding.hpp"
#include "simd.hpp"

namespace hgp {
namespace HGP_ISA_NAMESPACE {

using simd::V;
using simd::W;

void linearised_moments_kernel(int n, int d, bool adds_state, const double* mu, const double* factor,
                               const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                               double* cov) {
  const int outputs = padded_points(n), vectors = outputs / W;
  double* gradients = scratch;                           // (d x P): the Jacobian's rows, padded
  double* product = gradients + size_t(d) * outputs;     // (d x P): row c = column c of G L
  double* moment = product + size_t(d) * outputs;        // (n x P): rows of the covariance
  for (int r = 0; r < n; ++r) mean[r] = adds_state ? mu[r] + gp_mean[r] : gp_mean[r];
  for (int k = 0; k < d; ++k)
    for (int r = 0; r < outputs; ++r) gradients[size_t(k) * outputs + r] = r < n ? jacobian[size_t(k) * n + r] : 0.0;
  for (int c = 0; c < d; ++c) {
    double* row = product + size_t(c) * outputs;
    const double* column = factor + size_t(c) * d;  // L(c.., c)
    for (int r = 0; r < outputs; ++r) row[r] = adds_state && r >= c && r < n ? column[r] : 0.0;
    for (int v = 0; v < vectors; ++v) {
      V acc = simd::load(row + v * W);
      for (int k = c; k < d; ++k) acc = acc + simd::load(gradients + size_t(k) * outputs + v * W) * column[k];
      simd::store(row + v * W, acc);
    }
  }
  for (int r = 0; r < n; ++r)
    for (int v = 0; v < vectors; ++v) simd::store(moment + size_t(r) * outputs + v * W, simd::zero());
  for (int c = 0; c < d; ++c) {
    const double* row = product + size_t(c) * outputs;
    for (int r = 0; r < n; ++r) {
      const double a = row[r];
      double* out = moment + size_t(r) * outputs;
      for (int v = 0; v < vectors; ++v) simd::store(out + v * W, simd::load(out + v * W) + a * simd::load(row + v * W));
    }
  }
  for (int r = 0; r < n; ++r)
    for (int s = 0; s < n; ++s) cov[size_t(r) * n + s] = moment[size_t(r) * outputs + s];
}

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
