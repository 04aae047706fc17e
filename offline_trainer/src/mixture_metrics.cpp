// mixture_metrics.cpp - Gaussian-mixture log densities (full and diagonal), most-likely RMSE.
#include "mixture_metrics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "numeric_constants.hpp"

namespace hgp {
namespace {

// Lower Cholesky factor of the symmetric part of `cov`. When it is not positive definite, adds
// jitter * I with jitter = 1e-12, 1e-11, ... 1e-2 times the mean diagonal (1 if that is not
// positive) until it is; counts one repair. Returns false only if even that fails (NaN input).
bool factor_with_repair(const Eigen::MatrixXd& cov, Eigen::MatrixXd* chol, int* repairs) {
  const Eigen::MatrixXd sym = 0.5 * (cov + cov.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(sym);
  auto usable = [](const Eigen::LLT<Eigen::MatrixXd>& f) {
    if (f.info() != Eigen::Success) return false;
    const Eigen::MatrixXd l = f.matrixL();
    return (l.diagonal().array() > 0).all() && l.allFinite();
  };
  if (usable(llt)) {
    *chol = llt.matrixL();
    return true;
  }
  const double mean_diag = sym.diagonal().mean();
  const double scale = mean_diag > 0 && std::isfinite(mean_diag) ? mean_diag : 1.0;
  for (double rel = 1e-12; rel <= 1e-2 * 1.0001; rel *= 10) {
    llt.compute(sym + Eigen::MatrixXd::Identity(sym.rows(), sym.cols()) * (rel * scale));
    if (usable(llt)) {
      *chol = llt.matrixL();
      if (repairs) ++*repairs;
      return true;
    }
  }
  return false;
}

// 1 / sqrt of the diagonal, each entry <= 0 raised by the same jitter rule (one repair per
// component, not per entry).
bool diagonal_with_repair(const Eigen::MatrixXd& cov, Eigen::VectorXd* inv_std, int* repairs) {
  Eigen::VectorXd d = cov.diagonal();
  if (!d.allFinite()) return false;
  if ((d.array() <= 0).any()) {
    const double mean_diag = d.mean();
    const double scale = mean_diag > 0 ? mean_diag : 1.0;
    double rel = 1e-12;
    while ((d.array() <= 0).any()) {
      if (rel > 1e-2 * 1.0001) return false;
      d = cov.diagonal().array() + rel * scale;
      rel *= 10;
    }
    if (repairs) ++*repairs;
  }
  *inv_std = d.array().rsqrt();
  return true;
}

}  // namespace

void GaussianMixture::add(double w, int component_mode, const Eigen::VectorXd& mu,
                          const Eigen::MatrixXd& sigma) {
  if (dim == 0) dim = static_cast<int>(mu.size());
  weight.push_back(w);
  mode.push_back(component_mode);
  mean.push_back(mu);
  cov.push_back(sigma);
}

int most_likely_component(const GaussianMixture& mixture) {
  int best = -1;
  for (int k = 0; k < mixture.size(); ++k)
    if (best < 0 || mixture.weight[k] > mixture.weight[best]) best = k;
  return best;
}

double log_sum_exp(const std::vector<double>& terms) {
  double top = -std::numeric_limits<double>::infinity();
  for (double t : terms) top = std::max(top, t);
  if (!std::isfinite(top)) return top;  // empty, all -inf (or a +inf / NaN term passes through)
  double sum = 0;
  for (double t : terms) sum += std::exp(t - top);
  return top + std::log(sum);
}

MixtureDensity::MixtureDensity(const GaussianMixture& mixture, CovarianceForm form)
    : form_(form), dim_(mixture.dim) {
  for (int k = 0; k < mixture.size(); ++k) {
    if (!(mixture.weight[k] > 0)) continue;
    Component c;
    c.log_weight = std::log(mixture.weight[k]);
    c.mean = mixture.mean[k];
    double log_det = 0;
    if (form == CovarianceForm::kFull) {
      if (!factor_with_repair(mixture.cov[k], &c.chol, &repairs_)) {
        c.log_weight = std::numeric_limits<double>::quiet_NaN();  // NaN covariance: poison the result
        c.log_norm = 0;
        components_.push_back(std::move(c));
        continue;
      }
      log_det = 2 * c.chol.diagonal().array().log().sum();
    } else {
      if (!diagonal_with_repair(mixture.cov[k], &c.inv_std, &repairs_)) {
        c.log_weight = std::numeric_limits<double>::quiet_NaN();
        components_.push_back(std::move(c));
        continue;
      }
      log_det = -2 * c.inv_std.array().log().sum();
    }
    c.log_norm = -0.5 * (dim_ * kLog2Pi + log_det);
    components_.push_back(std::move(c));
  }
}

double MixtureDensity::log_density(const Eigen::VectorXd& x) const {
  std::vector<double> terms;
  terms.reserve(components_.size());
  for (const Component& c : components_) {
    double maha = 0;
    if (form_ == CovarianceForm::kFull) {
      const Eigen::VectorXd z = c.chol.triangularView<Eigen::Lower>().solve(x - c.mean);
      maha = z.squaredNorm();
    } else {
      maha = ((x - c.mean).array() * c.inv_std.array()).square().sum();
    }
    terms.push_back(c.log_weight + c.log_norm - 0.5 * maha);
  }
  return log_sum_exp(terms);
}

double gaussian_log_density(const Eigen::VectorXd& x, const Eigen::VectorXd& mean,
                            const Eigen::MatrixXd& cov, CovarianceForm form, int* repairs) {
  GaussianMixture single;
  single.add(1.0, -1, mean, cov);
  const MixtureDensity density(single, form);
  if (repairs) *repairs += density.covariance_repairs();
  return density.log_density(x);
}

double matrix_mean(const Eigen::MatrixXd& values) {
  return values.size() ? values.mean() : std::numeric_limits<double>::quiet_NaN();
}

double matrix_median(const Eigen::MatrixXd& values) {
  if (!values.size()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v(values.data(), values.data() + values.size());
  const size_t half = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + half, v.end());
  const double upper = v[half];
  if (v.size() % 2) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + half));
}

double matrix_std(const Eigen::MatrixXd& values) {
  if (!values.size()) return std::numeric_limits<double>::quiet_NaN();
  const double m = values.mean();
  return std::sqrt((values.array() - m).square().mean());
}

double PredictionScores::nll_mean() const { return matrix_mean(nll_full); }
double PredictionScores::nll_std() const { return matrix_std(nll_full); }
double PredictionScores::nll_median() const { return matrix_median(nll_full); }
double PredictionScores::nll_diag_mean() const { return matrix_mean(nll_diag); }
double PredictionScores::nll_diag_std() const { return matrix_std(nll_diag); }

double PredictionScores::rmse() const {
  const double count = double(n_trials) * horizon * n_x;
  return count > 0 ? std::sqrt(squared_error.sum() / count) : std::numeric_limits<double>::quiet_NaN();
}

Eigen::VectorXd PredictionScores::nll_mean_per_step() const {
  return nll_full.colwise().mean().transpose();
}
Eigen::VectorXd PredictionScores::nll_diag_mean_per_step() const {
  return nll_diag.colwise().mean().transpose();
}
Eigen::VectorXd PredictionScores::rmse_per_step() const {
  return (squared_error.colwise().mean().transpose() / double(n_x)).array().sqrt();
}

bool check_prediction_shape(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                            std::string* error) {
  const int horizon = static_cast<int>(steps.size()) - 1;
  if (horizon < 1) {
    *error = "a prediction needs p(x0) and at least one predicted step";
    return false;
  }
  for (int t = 0; t <= horizon; ++t) {
    if (steps[t].size() == 0 || steps[t].dim != test.n_x) {
      *error = "predicted step " + std::to_string(t) + " is empty or has dimension " +
               std::to_string(steps[t].dim) + ", the test trials have n_x = " + std::to_string(test.n_x);
      return false;
    }
  }
  if (test.trials.empty()) {
    *error = "no test trials";
    return false;
  }
  for (const Trial& trial : test.trials)
    if (trial.steps() < horizon + 1) {
      *error = "test trial " + std::to_string(trial.id) + " has " + std::to_string(trial.steps()) +
               " rows, the horizon needs " + std::to_string(horizon + 1);
      return false;
    }
  return true;
}

bool score_prediction(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                      PredictionScores* scores, std::string* error) {
  if (!check_prediction_shape(steps, test, error)) return false;
  const int horizon = static_cast<int>(steps.size()) - 1;
  PredictionScores s;
  s.n_trials = static_cast<int>(test.trials.size());
  s.horizon = horizon;
  s.n_x = test.n_x;
  s.nll_full.resize(s.n_trials, horizon);
  s.nll_diag.resize(s.n_trials, horizon);
  s.squared_error.resize(s.n_trials, horizon);
  for (int t = 1; t <= horizon; ++t) {
    const GaussianMixture& mix = steps[t];
    const MixtureDensity full(mix, CovarianceForm::kFull);
    const MixtureDensity diag(mix, CovarianceForm::kDiagonal);
    s.covariance_repairs += full.covariance_repairs() + diag.covariance_repairs();
    const Eigen::VectorXd& best_mean = mix.mean[most_likely_component(mix)];
    for (int r = 0; r < s.n_trials; ++r) {
      const Eigen::VectorXd x = test.trials[r].X.row(t).transpose();
      s.nll_full(r, t - 1) = -full.log_density(x);
      s.nll_diag(r, t - 1) = -diag.log_density(x);
      s.squared_error(r, t - 1) = (best_mean - x).squaredNorm();
    }
  }
  if (!s.nll_full.allFinite() || !s.nll_diag.allFinite()) {
    *error = "a log density is not finite (a NaN or non-PSD covariance in the prediction)";
    return false;
  }
  *scores = std::move(s);
  return true;
}

}  // namespace hgp
