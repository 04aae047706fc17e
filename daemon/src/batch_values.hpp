// batch_values.hpp - the arrays of a validated batch request (request_validator.hpp,
// RequestView.batch), copied out of the wire into memory sized once for the limits and
// checked as a single request's are (finite, symmetric PSD, bounds ordered), then the
// runtime's hgp_batch_request and hgp_cost point into them.
#pragma once

#include <vector>

#include "hgp/hgp.h"
#include "request_validator.hpp"

namespace hgpd {

class BatchValues {
 public:
  explicit BatchValues(const RequestLimits& limits);  // the only allocation

  // False with *result set; else *request (and its cost, in reply mode COST) point here.
  bool decode(const uint8_t* data, const RequestView& view, hgp_batch_request* request,
              Validation* result);

  // Candidate c's policy: with one gain per candidate and a time-varying policy, its gain
  // repeated per step in `gains` (max_policy_steps x n_u x n_x, the caller's: threads helping
  // with one batch each use their own).
  hgp_policy candidate(int c, double* gains) const;

 private:
  int32_t gain_steps_ = 1, policy_steps_ = 1, n_x_ = 0, n_u_ = 0;
  std::vector<double> x0_mean_, x0_cov_, K_, k_, S_, u_min_, u_max_;
  std::vector<double> x_target_, x_weight_, u_target_, u_weight_, scratch_;
  std::vector<hgp_policy> policies_;
  hgp_cost cost_{};
};

}  // namespace hgpd
