// particle_mixture.cpp - one step's particles -> DPGMM -> Gaussian mixture.
#include "particle_mixture.hpp"

#include <Eigen/Eigenvalues>

#include "dpgmm.hpp"

namespace hgp {

GaussianMixture mixture_from_responsibilities(const Eigen::MatrixXd& particles,
                                              const Eigen::MatrixXd& responsibility,
                                              double reg_covar, double min_cluster_mass) {
  const int dim = static_cast<int>(particles.cols());
  const Eigen::VectorXd mass = responsibility.colwise().sum().transpose();  // N_k
  double total = 0;
  for (int k = 0; k < mass.size(); ++k)
    if (mass[k] >= min_cluster_mass) total += mass[k];
  GaussianMixture mixture;
  mixture.dim = dim;
  for (int k = 0; k < mass.size(); ++k) {
    if (mass[k] < min_cluster_mass) continue;
    const Eigen::VectorXd r = responsibility.col(k);
    const Eigen::VectorXd mu = particles.transpose() * r / mass[k];
    const Eigen::MatrixXd centred = particles.rowwise() - mu.transpose();
    Eigen::MatrixXd cov = centred.transpose() * r.asDiagonal() * centred / mass[k];
    cov = 0.5 * (cov + cov.transpose());
    cov.diagonal().array() += reg_covar;
    mixture.add(mass[k] / total, -1, mu, cov);
  }
  return mixture;
}

int floor_covariances(const Eigen::VectorXd& floor, GaussianMixture* mixture) {
  if (floor.size() != mixture->dim || !(floor.array() > 0).all() || !floor.allFinite()) return 0;
  const Eigen::ArrayXd scale = floor.array().sqrt();
  int changed = 0;
  for (Eigen::MatrixXd& cov : mixture->cov) {
    Eigen::MatrixXd w = (cov.array().colwise() / scale).rowwise() / scale.transpose();
    w = 0.5 * (w + w.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(w);
    if (eig.info() != Eigen::Success || eig.eigenvalues().minCoeff() >= 1.0) continue;
    const Eigen::VectorXd raised = eig.eigenvalues().cwiseMax(1.0);
    w = eig.eigenvectors() * raised.asDiagonal() * eig.eigenvectors().transpose();
    cov = (w.array().colwise() * scale).rowwise() * scale.transpose();
    cov = 0.5 * (cov + cov.transpose());
    ++changed;
  }
  return changed;
}

bool fit_particle_mixture(const Eigen::MatrixXd& particles, const ParticleMixtureOptions& options,
                          GaussianMixture* mixture, ParticleMixtureReport* report,
                          std::string* error) {
  if (particles.rows() < 1 || particles.cols() < 1) {
    *error = "fit_particle_mixture: no particles";
    return false;
  }
  if (!particles.allFinite()) {
    *error = "fit_particle_mixture: a particle is not finite (the propagation diverged)";
    return false;
  }
  ParticleMixtureReport local;
  DpgmmOptions dp;
  dp.kmax = options.kmax;
  dp.alpha = options.alpha;
  dp.n_init = options.n_init;
  dp.seed = options.seed;
  dp.threads = 1;
  DpgmmResult fit;
  std::string why;
  if (fit_dpgmm(particles, dp, &fit, &why)) {
    local.covariance_repairs = fit.covariance_repairs;
    const Eigen::MatrixXd resp = fit.log_responsibility.array().exp().matrix();
    *mixture = mixture_from_responsibilities(particles, resp, options.reg_covar,
                                             options.min_cluster_mass);
  } else {
    local.single_gaussian_fallback = true;
    local.fallback_reason = why;
    const Eigen::MatrixXd one = Eigen::MatrixXd::Ones(particles.rows(), 1);
    *mixture = mixture_from_responsibilities(particles, one, options.reg_covar, 0.0);
  }
  if (report) *report = local;
  return true;
}

}  // namespace hgp
