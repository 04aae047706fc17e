// Tests of the ziggurat's table: equal layer areas (what makes the layered rejection
// exact), closure at the top layer, and edges that shrink to 0.
#include <catch2/catch.hpp>

#include <cmath>

#include "ziggurat.hpp"

namespace {
using Real = long double;
Real f(Real x) { return std::exp(-x * x / 2); }
}  // namespace

TEST_CASE("ziggurat layers all have the area v, the tail included", "[lib][sampler]") {
  const hgp::Ziggurat& z = hgp::ziggurat();
  const int n = hgp::Ziggurat::kLayers;
  const Real r = z.edge[1];
  CHECK(r == hgp::Ziggurat::kTailStart);
  // Layer 0: the strip under f(r) plus the tail, independently of the table's own v.
  const Real tail = std::sqrt(std::acos(Real(-1)) / 2) * std::erfc(r / std::sqrt(Real(2)));
  const Real v = r * f(r) + tail;
  CHECK(std::fabs(Real(z.area) - v) < 1e-15L * v);
  CHECK(std::fabs(Real(z.edge[0]) * f(r) - v) < 1e-14L * v);
  // Layers 1 .. n-1, the top one (up to f(0) = 1) included: its area closes the recursion.
  Real worst = 0;
  for (int i = 1; i < n; ++i) {
    CHECK(z.edge[i + 1] < z.edge[i]);
    const Real area = Real(z.edge[i]) * (f(z.edge[i + 1]) - f(z.edge[i]));
    worst = std::max(worst, std::fabs(area - v) / v);
  }
  CHECK(z.edge[n] == 0);
  // Rounding the edges to double moves an area by ~1e-13 at most; a wrong r moves the
  // top layer's by far more (r + 1e-12 gives ~1e-9).
  CHECK(worst < 1e-11L);
  for (int i = 0; i <= n; ++i) CHECK(std::fabs(z.height[i] - f(z.edge[i])) <= 1e-16L);
}
