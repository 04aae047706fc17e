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
namespace {

using simd::V;
using simd::W;

// G vectors of row r of (G L)(G L)^T from lane `first`, in registers: sum over c in
// ascending order of product(c, r) product(c, ..).
template <int G>
inline void moment_row(const double* __restrict product, int d, int outputs, int r, int first,
                       double* __restrict out) {
  V acc[G];
  for (int g = 0; g < G; ++g) acc[g] = simd::zero();
  for (int c = 0; c < d; ++c) {
    const double* row = product + size_t(c) * outputs;
    const double a = row[r];
    for (int g = 0; g < G; ++g) acc[g] += a * simd::load(row + first + g * W);
  }
  for (int g = 0; g < G; ++g) simd::store(out + first + g * W, acc[g]);
}

}  // namespace

void linearised_moments_kernel(int n, int d, bool adds_state, const double* mu, const double* factor,
                               const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                               double* cov) {
  const int outputs = padded_points(n), vectors = outputs / W;
  double* product = scratch;                         // (d x P): row c = column c of G L
  double* moment = product + size_t(d) * outputs;    // (n x P): the lower triangle's rows
  for (int r = 0; r < n; ++r) mean[r] = adds_state ? mu[r] + gp_mean[r] : gp_mean[r];
  for (int c = 0; c < d; ++c) {
    double* row = product + size_t(c) * outputs;
    const double* column = factor + size_t(c) * d;  // L(c.., c)
    for (int r = 0; r < outputs; ++r) row[r] = adds_state && r >= c && r < n ? column[r] : 0.0;
    for (int v = 0; v < vectors; ++v) {
      V acc = simd::load(row + v * W);
      for (int k = c; k < d; ++k) acc = acc + simd::load(jacobian + size_t(k) * outputs + v * W) * column[k];
      simd::store(row + v * W, acc);
    }
  }
  // Row r up to its diagonal (whole vectors), then mirrored: entry (r, s) and (s, r) are
  // the same products (multiplication commutes), so the matrix is symmetric to the bit.
  for (int r = 0; r < n; ++r) {
    double* out = moment + size_t(r) * outputs;
    const int row_vectors = r / W + 1;
    int v = 0;
    for (; v + 4 <= row_vectors; v += 4) moment_row<4>(product, d, outputs, r, v * W, out);
    switch (row_vectors - v) {
      case 3: moment_row<3>(product, d, outputs, r, v * W, out); break;
      case 2: moment_row<2>(product, d, outputs, r, v * W, out); break;
      case 1: moment_row<1>(product, d, outputs, r, v * W, out); break;
      default: break;
    }
    for (int s = 0; s <= r; ++s) cov[size_t(r) * n + s] = cov[size_t(s) * n + r] = out[s];
  }
}

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
