// rounding_bounds.hpp - the unit roundoff and gamma_k of floating-point error analysis,
// for the certified guard paths' proofs.
#pragma once

#include <cfloat>

namespace hgp {

constexpr double kUnitRoundoff = DBL_EPSILON / 2;  // u

// gamma_k = k u / (1 - k u), the classical bound of k successive roundings (Higham 3.1):
// prod (1 + d_i)^(+-1) over k roundings lies in [1 - gamma_k, 1 + gamma_k].
inline double rounding_gamma(double k) { return k * kUnitRoundoff / (1 - k * kUnitRoundoff); }

}  // namespace hgp
