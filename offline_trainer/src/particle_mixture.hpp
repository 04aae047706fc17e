// particle_mixture.hpp - the density the paper's baselines are scored with: a DPGMM fitted
// to one step's particles, turned into a plain Gaussian mixture (mixture_metrics.hpp).
//
// The DPGMM (dpgmm.hpp, sklearn's BayesianGaussianMixture) is fitted with a small truncation
// (kmax = 5 by default). Its variational posterior is then summarised by plug-in estimates from
// the final responsibilities r_nk, in the particles' natural units:
//   N_k = sum_n r_nk,  w_k = N_k / sum_j N_j,  mu_k = sum_n r_nk x_n / N_k,
//   Sigma_k = sum_n r_nk (x_n - mu_k)(x_n - mu_k)^T / N_k + reg_covar I
// (the M-step statistics sklearn forms; reg_covar in natural units, as sklearn adds it).
// Clusters with N_k below min_cluster_mass are dropped. If the DPGMM cannot be fitted (every
// particle identical in every dimension, too few particles), the mixture is the single Gaussian
// of the particles' sample mean and (population) covariance + reg_covar I, and the report says so.
//
// Covariance floor (floor_covariances, applied by the baselines' particle loop). A cluster of a
// few particles, or of particles that landed close together, has a covariance far narrower than
// anything the model predicts, and one test point outside it scores an NLL of 1e3-1e4 (issue 19:
// D15 NLL 6,499 +- 19,736 from 50 particles). Every component is therefore raised to at least
// diag(f) in the Loewner order, f_d = the median over the particles of the one-step predictive
// variance (noise included) the model sampled this step's particles with: each particle is one
// draw from N(x_t-1 + m, v), so a cluster narrower than v is an artefact of few particles, not a
// prediction the model makes. Raising is in whitened coordinates, W = F^-1/2 Sigma F^-1/2:
// eigenvalues of W below 1 are set to 1, so Sigma' >= Sigma, Sigma' >= diag(f), and a component
// already >= diag(f) is left exactly as it was.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "mixture_metrics.hpp"

namespace hgp {

struct ParticleMixtureOptions {
  int kmax = 5;                   // DPGMM truncation
  double alpha = 0.1;             // stick-breaking concentration (docs/DESIGN.md §1)
  int n_init = 1;                 // DPGMM initialisations
  double reg_covar = 1e-6;        // added to every component covariance, natural units
  double min_cluster_mass = 1e-6; // clusters with N_k below this (in particles) are dropped
  std::uint64_t seed = 0;         // the DPGMM's k-means streams
};

struct ParticleMixtureReport {
  bool single_gaussian_fallback = false;  // the DPGMM could not be fitted (see above)
  std::string fallback_reason;            // why, when it could not
  int covariance_repairs = 0;             // the DPGMM's own Cholesky repairs
};

// particles: (N x dim), one particle per row. Fills *mixture (mode = -1 for every component).
// False with a one-line *error only for empty or non-finite input.
bool fit_particle_mixture(const Eigen::MatrixXd& particles, const ParticleMixtureOptions& options,
                          GaussianMixture* mixture, ParticleMixtureReport* report,
                          std::string* error);

// Raises every component's covariance of *mixture to at least diag(floor) as described above;
// returns the number of components changed. floor (dim): a no-op unless every entry is > 0.
int floor_covariances(const Eigen::VectorXd& floor, GaussianMixture* mixture);

// The plug-in mixture of responsibilities (N x K, rows = particles) over particles (N x dim),
// as defined at the top of this file. Exposed for tests.
GaussianMixture mixture_from_responsibilities(const Eigen::MatrixXd& particles,
                                              const Eigen::MatrixXd& responsibility,
                                              double reg_covar, double min_cluster_mass);

}  // namespace hgp
