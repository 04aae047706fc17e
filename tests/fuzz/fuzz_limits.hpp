// fuzz_limits.hpp - the request limits both request fuzz targets check against: those of a
// small model (n_x 2, n_u 1, 3 modes), so the seed corpus's requests are valid.
#pragma once

#include "request_validator.hpp"

inline hgpd::RequestLimits fuzz_request_limits() {
  hgpd::RequestLimits limits;
  limits.n_x = 2;
  limits.n_u = 1;
  limits.n_modes = 3;
  limits.max_horizon = 20;
  limits.max_components = 4;
  limits.max_mc_samples = 64;
  return limits;
}
