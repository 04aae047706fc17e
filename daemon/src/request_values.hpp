// request_values.hpp - the arrays of a validated request, copied out of the wire into
// memory sized once for the limits, and the value checks that need them: finite numbers,
// symmetric PSD covariances, u_min <= u_max. Then the runtime's request points into them.
#pragma once

#include <vector>

#include "hgp/hgp.h"
#include "request_validator.hpp"

namespace hgpd {

// Largest magnitude accepted (as the scenario reader does), so products stay finite.
constexpr double kMaxMagnitude = 1e100;

// Symmetric (to 1e-9 relative) and PSD, else false with *result naming `name`[step];
// scratch holds n x n doubles.
bool check_symmetric_psd(const double* matrix, int n, const char* name, int step, double* scratch,
                         Validation* result);

// Copies `count` big-endian doubles; false on the first NaN, Inf or value beyond
// kMaxMagnitude, with its index.
bool copy_finite(const uint8_t* source, size_t count, double* out, size_t* bad_index);

// The checks a single and a batch request share, on their decoded arrays: the UT
// parameters, x0_cov and every step's policy noise S symmetric PSD, u_min <= u_max.
// scratch holds max(n_x, n_u)^2 doubles.
bool check_shared_values(const RequestView& view, const double* x0_cov, const double* S,
                         const double* u_min, const double* u_max, double* scratch,
                         Validation* result);

class RequestValues {
 public:
  explicit RequestValues(const RequestLimits& limits);  // the only allocation

  // Copies the arrays of `view` (validated against the same limits) out of `data`, checks
  // their values and fills *request (pointing into this object). False with *result set.
  bool decode(const uint8_t* data, const RequestView& view, hgp_rollout_request* request,
              Validation* result);

 private:
  std::vector<double> x0_mean_, x0_cov_, K_, k_, S_, u_min_, u_max_;
  std::vector<double> cholesky_scratch_;  // (max(n_x, n_u)^2)
};

}  // namespace hgpd
