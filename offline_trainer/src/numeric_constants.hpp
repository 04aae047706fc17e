// numeric_constants.hpp - constants several trainer files use.
#pragma once

#include <limits>

namespace hgp {

constexpr double kLog2Pi = 1.8378770664093454836;  // log(2 pi), correctly rounded
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace hgp
