// gp_builder.cpp - GpSpec arrays from data and hyperparameters (FITC / VFE).
//
// Per output, with Kuu = K(Z, Z) + jitter I = L L^T, Kuf = K(Z, X):
//   Lambda = noise I                         (VFE, Titsias 2009)
//   Lambda = diag(Kff - Qff) + noise I       (FITC, Snelson & Ghahramani 2006), Qff = Kfu Kuu^-1 Kuf
//   A = L^-1 Kuf Lambda^-1/2,  B = I + A A^T = L_B L_B^T
//   weights = L^-T L_B^-T L_B^-1 A Lambda^-1/2 (y - output_mean)
// so that mean = k^T weights and var = k** - |L^-1 k|^2 + |L_B^-1 L^-1 k|^2.
//
// Exact case (no inducing points given: Z = X). Then the runtime's equations are
// those of the exact GP if Kuf = Kuu, and the jitter is moved out of the noise:
// K + noise I = (K + jitter I) + (noise - jitter) I, so with Kuf = Kuu = K + jitter I,
// Lambda = (noise - jitter) I (FITC's diagonal correction is then exactly 0) the
// prediction is that of the exact GP up to rounding, jitter included. The weights
// are computed from the well-conditioned K + noise I directly.
#include "gp_builder.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <algorithm>

namespace hgp {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// SE-ARD kernel matrix between the columns of a (n_in x na) and b (n_in x nb).
MatrixXd se_ard(const MatrixXd& a, const MatrixXd& b, const VectorXd& inverse_lengthscale,
                double signal_var) {
  const MatrixXd as = inverse_lengthscale.asDiagonal() * a;
  const MatrixXd bs = inverse_lengthscale.asDiagonal() * b;
  MatrixXd k(a.cols(), b.cols());
  for (Eigen::Index j = 0; j < b.cols(); ++j)
    for (Eigen::Index i = 0; i < a.cols(); ++i)
      k(i, j) = signal_var * std::exp(-0.5 * (as.col(i) - bs.col(j)).squaredNorm());
  return k;
}

bool fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

// Cholesky of kuu + jitter * signal_var * I with escalation x10 up to 1e-4 relative.
bool factor_with_jitter(const MatrixXd& kuu, double signal_var, double jitter,
                        Eigen::LLT<MatrixXd>* llt, double* jitter_abs) {
  const Eigen::Index m = kuu.rows();
  for (double relative = jitter; relative <= 1e-4 * 1.0000001; relative *= 10) {
    llt->compute(kuu + (relative * signal_var) * MatrixXd::Identity(m, m));
    if (llt->info() == Eigen::Success) {
      *jitter_abs = relative * signal_var;
      return true;
    }
    if (relative == 0) relative = 1e-13;  // a zero jitter escalates from 1e-12
  }
  return false;
}

}  // namespace

bool build_gp_spec(const GpBuildInput& input, GpSpec* spec, std::string* error,
                   double* jitter_used) {
  const int n_in = input.n_in, n_out = input.n_out, n = input.n_train;
  const bool exact = input.inducing.empty();
  const int m = exact ? n : input.n_inducing;
  if (n_in <= 0 || n_out <= 0 || n <= 0 || m <= 0 || !input.inputs || !input.targets)
    return fail(error, "gp builder: empty sizes or missing data");
  if (int(input.hyper.size()) != n_out || int(input.output_mean.size()) != n_out)
    return fail(error, "gp builder: need one hyperparameter set and output mean per output");
  if (!exact && int(input.inducing.size()) != n_out)
    return fail(error, "gp builder: need one inducing set per output");
  if (!(input.jitter >= 0)) return fail(error, "gp builder: negative jitter");

  const Eigen::Map<const MatrixXd> x(input.inputs, n_in, n);
  const Eigen::Map<const MatrixXd> y(input.targets, n, n_out);

  spec->n_in = n_in;
  spec->n_out = n_out;
  spec->n_inducing = m;
  spec->output_mean = input.output_mean;
  spec->lengthscale.assign(size_t(n_in) * n_out, 0);
  spec->signal_var.assign(n_out, 0);
  spec->noise_var.assign(n_out, 0);
  spec->inducing.assign(size_t(n_in) * m * n_out, 0);
  spec->weights.assign(size_t(m) * n_out, 0);
  spec->chol_kuu.assign(size_t(m) * m * n_out, 0);
  spec->chol_b.assign(size_t(m) * m * n_out, 0);
  double largest_jitter = 0;

  for (int d = 0; d < n_out; ++d) {
    const GpHyper& h = input.hyper[d];
    if (int(h.lengthscale.size()) != n_in) return fail(error, "gp builder: lengthscale size");
    for (double l : h.lengthscale)
      if (!(l > 0) || !std::isfinite(l)) return fail(error, "gp builder: lengthscale not positive");
    if (!(h.signal_var > 0) || !(h.noise_var > 0) || !std::isfinite(h.signal_var) ||
        !std::isfinite(h.noise_var))
      return fail(error, "gp builder: signal and noise variances must be positive");
    VectorXd inverse_lengthscale(n_in);
    for (int i = 0; i < n_in; ++i) inverse_lengthscale[i] = 1.0 / h.lengthscale[i];

    MatrixXd z;
    if (exact) {
      z = x;
    } else {
      if (input.inducing[d].size() != size_t(n_in) * m)
        return fail(error, "gp builder: inducing set has the wrong size");
      z = Eigen::Map<const MatrixXd>(input.inducing[d].data(), n_in, m);
    }
    const VectorXd residual = y.col(d).array() - input.output_mean[d];

    const MatrixXd kuu = se_ard(z, z, inverse_lengthscale, h.signal_var);
    Eigen::LLT<MatrixXd> llt_uu;
    double jitter_abs = 0;
    if (!factor_with_jitter(kuu, h.signal_var, input.jitter, &llt_uu, &jitter_abs))
      return fail(error, "gp builder: K_uu not positive definite even with 1e-4 jitter (output " +
                             std::to_string(d) + ")");
    largest_jitter = std::max(largest_jitter, jitter_abs / h.signal_var);
    const MatrixXd l_uu = llt_uu.matrixL();

    MatrixXd a;        // L^-1 Kuf Lambda^-1/2   (m x n)
    VectorXd lambda;   // (n)
    VectorXd weights;  // (m)
    if (exact) {
      const double reduced_noise = h.noise_var - jitter_abs;
      if (!(reduced_noise > 0))
        return fail(error, "gp builder: jitter needed exceeds the noise variance (output " +
                               std::to_string(d) + ")");
      lambda = VectorXd::Constant(n, reduced_noise);
      a = l_uu.transpose() / std::sqrt(reduced_noise);  // L^-1 (L L^T) = L^T
      MatrixXd k_noisy = kuu;
      k_noisy.diagonal().array() += h.noise_var;
      Eigen::LLT<MatrixXd> llt_noisy(k_noisy);
      if (llt_noisy.info() != Eigen::Success)
        return fail(error, "gp builder: K + noise I not positive definite");
      weights = llt_noisy.solve(residual);
    } else {
      const MatrixXd kuf = se_ard(z, x, inverse_lengthscale, h.signal_var);
      const MatrixXd v = llt_uu.matrixL().solve(kuf);  // L^-1 Kuf
      lambda = VectorXd::Constant(n, h.noise_var);
      if (input.method == SparseMethod::kFitc) {
        // diag(Kff) = signal_var; diag(Qff) = |L^-1 k_u(x_i)|^2.
        const VectorXd q_diag = v.colwise().squaredNorm().transpose();
        lambda.array() += (h.signal_var - q_diag.array()).max(0.0);
      }
      a = v * lambda.cwiseSqrt().cwiseInverse().asDiagonal();
    }
    MatrixXd b = MatrixXd::Identity(m, m);
    b.selfadjointView<Eigen::Lower>().rankUpdate(a);
    Eigen::LLT<MatrixXd> llt_b(b);
    if (llt_b.info() != Eigen::Success) return fail(error, "gp builder: B not positive definite");
    const MatrixXd l_b = llt_b.matrixL();
    if (!exact) {
      const VectorXd rhs = a * (residual.array() / lambda.array().sqrt()).matrix();
      const VectorXd t = llt_b.solve(rhs);  // B^-1 A Lambda^-1/2 r
      weights = llt_uu.matrixU().solve(t);  // L^-T ...
    }

    for (int i = 0; i < n_in; ++i) spec->lengthscale[size_t(d) * n_in + i] = h.lengthscale[i];
    spec->signal_var[d] = h.signal_var;
    spec->noise_var[d] = h.noise_var;
    Eigen::Map<MatrixXd>(spec->inducing.data() + size_t(d) * n_in * m, n_in, m) = z;
    Eigen::Map<VectorXd>(spec->weights.data() + size_t(d) * m, m) = weights;
    Eigen::Map<MatrixXd>(spec->chol_kuu.data() + size_t(d) * m * m, m, m) =
        l_uu.triangularView<Eigen::Lower>();
    Eigen::Map<MatrixXd>(spec->chol_b.data() + size_t(d) * m * m, m, m) =
        l_b.triangularView<Eigen::Lower>();
  }
  if (jitter_used) *jitter_used = largest_jitter;
  return true;
}

}  // namespace hgp
