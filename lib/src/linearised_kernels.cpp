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

// G vectors of row c of G L (column c of it) from lane `first`, in registers: the identity's
// entry (when the state is added) plus sum over k >= c in ascending order of L(k, c) J(k, ..).
template <int G>
inline void product_row(const double* __restrict jacobian, const double* __restrict column, int c, int d,
                        int outputs, int first, double* __restrict row) {
  V acc[G];
  for (int g = 0; g < G; ++g) acc[g] = simd::load(row + first + g * W);
  for (int k = c; k < d; ++k) {
    const double b = column[k];
    const double* jk = jacobian + size_t(k) * outputs + first;
    for (int g = 0; g < G; ++g) acc[g] = acc[g] + simd::load(jk + g * W) * b;
  }
  for (int g = 0; g < G; ++g) simd::store(row + first + g * W, acc[g]);
}

// G vectors from lane `first` of rows r .. r + R - 1 of (G L)(G L)^T, in registers: sum over c
// in ascending order of product(c, r) product(c, ..); R rows share the loads and give R x G
// independent chains.
template <int G, int R>
inline void moment_rows(const double* __restrict product, int d, int outputs, int r, int first,
                        double* __restrict out) {
  V acc[R][G];
  for (int q = 0; q < R; ++q)
    for (int g = 0; g < G; ++g) acc[q][g] = simd::zero();
  for (int c = 0; c < d; ++c) {
    const double* row = product + size_t(c) * outputs;
    V p[G];
    for (int g = 0; g < G; ++g) p[g] = simd::load(row + first + g * W);
    for (int q = 0; q < R; ++q) {
      const double a = row[r + q];
      for (int g = 0; g < G; ++g) acc[q][g] += a * p[g];
    }
  }
  for (int q = 0; q < R; ++q)
    for (int g = 0; g < G; ++g) simd::store(out + size_t(q) * outputs + first + g * W, acc[q][g]);
}

// product_row and moment_rows over every vector they cover, up to 4 vectors at a time.
void product_row_all(const double* jacobian, const double* column, int c, int d, int outputs, double* row) {
  simd::in_groups_of_four(outputs / W, [&](auto group, int v) {
    product_row<decltype(group)::value>(jacobian, column, c, d, outputs, v * W, row);
  });
}

template <int R>
void moment_rows_all(const double* product, int d, int outputs, int r, int vectors, double* out) {
  simd::in_groups_of_four(vectors, [&](auto group, int v) {
    moment_rows<decltype(group)::value, R>(product, d, outputs, r, v * W, out);
  });
}

}  // namespace

void linearised_moments_kernel(int n, int d, bool adds_state, const double* mu, const double* factor,
                               const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                               double* cov) {
  const int outputs = padded_points(n);
  double* product = scratch;                         // (d x P): row c = column c of G L
  double* moment = product + size_t(d) * outputs;    // (n x P): the lower triangle's rows
  for (int r = 0; r < n; ++r) mean[r] = adds_state ? mu[r] + gp_mean[r] : gp_mean[r];
  for (int c = 0; c < d; ++c) {
    double* row = product + size_t(c) * outputs;
    const double* column = factor + size_t(c) * d;  // L(c.., c)
    for (int r = 0; r < outputs; ++r) row[r] = adds_state && r >= c && r < n ? column[r] : 0.0;
    product_row_all(jacobian, column, c, d, outputs, row);
  }
  // Rows up to their diagonal (whole vectors), two at a time, then mirrored: entry (r, s) and
  // (s, r) are the same products (multiplication commutes), so the matrix is symmetric to the bit.
  for (int r = 0; r < n; r += 2) {
    double* out = moment + size_t(r) * outputs;
    const int rows = r + 1 < n ? 2 : 1, row_vectors = (r + rows - 1) / W + 1;
    if (rows == 2)
      moment_rows_all<2>(product, d, outputs, r, row_vectors, out);
    else
      moment_rows_all<1>(product, d, outputs, r, row_vectors, out);
    for (int q = r; q < r + rows; ++q)
      for (int s = 0; s <= q; ++s) cov[size_t(q) * n + s] = cov[size_t(s) * n + q] = moment[size_t(q) * outputs + s];
  }
}

}  // namespace HGP_ISA_NAMESPACE
}  // namespace hgp
