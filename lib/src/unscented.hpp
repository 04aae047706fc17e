// unscented.hpp - the scaled unscented transform (Julier 2002, van der Merwe 2004):
// 2n+1 sigma points of a Gaussian and the weights that recover mean and covariance.
//
// Spread: lambda = alpha^2 (n + kappa) - n, points mean +- sqrt(n + lambda) L e_i with
// L L^T = cov. Weights: wm0 = lambda / (n + lambda), wc0 = wm0 + 1 - alpha^2 + beta,
// wi = 1 / (2 (n + lambda)) for the other 2n points.
// Defaults (hgp.h): alpha = 1, beta = 0, kappa = 2, the values of the paper's authors.
// Their code also added the GP's predictive variance at the centre point only; hgp
// uses the sigma-point expectation of the variance instead (see rollout.cpp).
// A tiny alpha (Merwe's 1e-3) gives weights of order +-1e6 whose cancellation makes
// long horizons diverge (docs/DESIGN.md §4: velocities of -250 m/s on the sliding mass).
#pragma once

namespace hgp {

struct UtWeights {
  int dim = 0;          // n
  double lambda = 0;
  double spread = 0;    // sqrt(n + lambda)
  double mean_centre = 0, cov_centre = 0, other = 0;  // wm0, wc0, wi
};

// Fills *weights; false when the parameters are outside the ranges of hgp/ut_params.h or
// n + lambda <= 0. alpha == 0 selects the defaults (alpha 1, beta 0, kappa 2).
bool ut_weights(int dim, double alpha, double beta, double kappa, UtWeights* weights);

inline int ut_point_count(int dim) { return 2 * dim + 1; }

// points (dim x (2 dim + 1)), column 0 the mean, columns 1..dim mean + spread L e_i,
// columns dim+1..2 dim mean - spread L e_i. factor (dim x dim) lower, column-major.
void ut_sigma_points(const UtWeights& weights, const double* mean, const double* factor,
                     double* points);

// Weighted mean (n_out) and covariance (n_out x n_out, symmetric) of the transformed
// points outputs (n_out x (2 dim + 1)). PSD by construction when wc0 >= 0; with a
// negative centre weight the caller repairs (factor_covariance).
void ut_moments(const UtWeights& weights, int n_out, const double* outputs, double* mean,
                double* cov);

// sum_p wm_p values[:, p] for values (n_out x (2 dim + 1)): the UT expectation of a
// per-point quantity such as the GP's predictive variance.
void ut_expectation(const UtWeights& weights, int n_out, const double* values, double* out);

}  // namespace hgp
