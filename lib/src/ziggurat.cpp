// ziggurat.cpp - the ziggurat's layers, computed from r by the equal-area recursion.
#include "ziggurat.hpp"

#include <cmath>

namespace hgp {

namespace {

Ziggurat make_ziggurat() {
  using Real = long double;
  const auto f = [](Real x) { return std::exp(-x * x / 2); };
  const Real r = Ziggurat::kTailStart;
  const Real half_pi = std::acos(Real(-1)) / 2;
  const Real v = r * f(r) + std::sqrt(half_pi) * std::erfc(r / std::sqrt(Real(2)));
  Ziggurat z;
  z.area = double(v);
  z.edge[0] = double(v / f(r));
  z.edge[1] = double(r);
  // Layer i - 1 has area x[i-1] (f(x[i]) - f(x[i-1])) = v.
  Real x = r;
  for (int i = 2; i < Ziggurat::kLayers; ++i) {
    x = std::sqrt(-2 * std::log(v / x + f(x)));
    z.edge[i] = double(x);
  }
  z.edge[Ziggurat::kLayers] = 0;
  for (int i = 0; i <= Ziggurat::kLayers; ++i) z.height[i] = double(f(Real(z.edge[i])));
  return z;
}

}  // namespace

const Ziggurat& ziggurat() {
  static const Ziggurat table = make_ziggurat();
  return table;
}

namespace {
// Built while the library loads, so that no request pays for it; a call from another
// static initialiser before this one still finds it built, by the function's static.
[[maybe_unused]] const Ziggurat& built_at_load = ziggurat();
}  // namespace

}  // namespace hgp
