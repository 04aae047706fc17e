// linearised_propagation.cpp - moments of the first-order propagation (linearised_propagation.hpp).
#include "linearised_propagation.hpp"

#include "kernel_table.hpp"

namespace hgp {

void linearised_moments(int n, int d, bool adds_state, const double* mu, const double* factor,
                        const double* gp_mean, const double* jacobian, double* scratch, double* mean,
                        double* cov) {
  active_kernels().linearised_moments(n, d, adds_state, mu, factor, gp_mean, jacobian, scratch, mean, cov);
}

}  // namespace hgp
