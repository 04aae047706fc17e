// mixture_metrics.hpp - the metrics of the paper's Table I for a predicted sequence of
// Gaussian mixtures, shared by `hgp-train eval` (hgp's rollout) and the baselines (a DPGMM
// fitted to particles): the same code scores every method.
//
// For a test trial x_0..x_T and a prediction p_t(x) = sum_k w_tk N(x; mu_tk, Sigma_tk),
// t = 1..H (step 0 is p(x_0) and is not scored):
//   NLL_t     = -log p_t(x_t), computed as -logsumexp_k(log w_tk + log N(x_t; mu_tk, Sigma_tk)),
//               so it is finite however far x_t is from every component (no density underflow);
//   full      = Sigma_tk as predicted (the headline metric);
//   diagonal  = diag(Sigma_tk) only (what the authors' code used; it ignores correlations);
//   NLL mean/std = mean and population std (ddof 0) over all (trial, step) pairs; the median
//               beside them (one test point far outside a tight component can rule a mean);
//   RMSE      = sqrt(mean over trials, steps t = 1..H and state dims i of (mu_t*,i - x_t,i)^2),
//               mu_t* the mean of the most likely component: highest weight, ties to the lower index.
// No density is ever floored. A component covariance that is not positive definite (a
// degenerate particle cluster, rounding) gets escalating diagonal jitter before it is
// factorised; each such repair is counted and reported, never hidden.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "trial_csv.hpp"

namespace hgp {

// One predicted step: a Gaussian mixture over R^dim.
struct GaussianMixture {
  int dim = 0;
  std::vector<double> weight;          // (K) >= 0; sum 1 (not required by the density)
  std::vector<int> mode;               // (K) the hybrid mode of each component; -1 = none (baselines)
  std::vector<Eigen::VectorXd> mean;   // (K) of (dim)
  std::vector<Eigen::MatrixXd> cov;    // (K) of (dim x dim), symmetric PSD

  int size() const { return static_cast<int>(weight.size()); }
  // Appends a component.
  void add(double w, int component_mode, const Eigen::VectorXd& mu, const Eigen::MatrixXd& sigma);
};

enum class CovarianceForm {
  kFull,      // the covariance as predicted
  kDiagonal,  // its diagonal only
};

// Index of the most likely component (highest weight; ties to the lower index); -1 if empty.
int most_likely_component(const GaussianMixture& mixture);

// A mixture factorised once for many density evaluations. Components of weight 0 are skipped.
class MixtureDensity {
 public:
  MixtureDensity(const GaussianMixture& mixture, CovarianceForm form);
  // log p(x), x of size dim; -inf only for a mixture without positive weight.
  double log_density(const Eigen::VectorXd& x) const;
  // Components whose covariance needed diagonal jitter to factorise.
  int covariance_repairs() const { return repairs_; }

 private:
  struct Component {
    double log_weight = 0;    // log w_k
    double log_norm = 0;      // -0.5 (dim log 2 pi + log det Sigma_k)
    Eigen::VectorXd mean;     // (dim)
    Eigen::MatrixXd chol;     // (dim x dim) lower Cholesky factor (full form)
    Eigen::VectorXd inv_std;  // (dim) 1 / sqrt(diag) (diagonal form)
  };
  CovarianceForm form_;
  int dim_ = 0;
  int repairs_ = 0;
  std::vector<Component> components_;
};

// log N(x; mean, cov) with the same factorisation and repair rule (repairs counted in *repairs
// when not null).
double gaussian_log_density(const Eigen::VectorXd& x, const Eigen::VectorXd& mean,
                            const Eigen::MatrixXd& cov, CovarianceForm form, int* repairs = nullptr);

// log sum_k exp(terms_k), stable (max shifted); -inf for no terms or all -inf.
double log_sum_exp(const std::vector<double>& terms);

// Scores of one prediction against a set of test trials.
struct PredictionScores {
  int n_trials = 0;
  int horizon = 0;                // H: steps scored, t = 1..H
  int n_x = 0;
  Eigen::MatrixXd nll_full;       // (n_trials x H) -log p_t(x_t), column t-1 = step t
  Eigen::MatrixXd nll_diag;       // (n_trials x H) the same with diagonal covariances
  Eigen::MatrixXd squared_error;  // (n_trials x H) sum over dims of (mu_t* - x_t)^2
  int covariance_repairs = 0;     // component factorisations that needed jitter (full + diag)
  int floored_densities = 0;      // always 0: no density is floored (kept so the JSON says so)

  double nll_mean() const;        // over trials and steps
  double nll_std() const;         // population std over trials and steps
  double nll_median() const;      // over trials and steps (mean of the middle two for an even count)
  double nll_diag_mean() const;
  double nll_diag_std() const;
  double rmse() const;            // sqrt(sum squared_error / (n_trials H n_x))
  Eigen::VectorXd nll_mean_per_step() const;       // (H) mean over trials
  Eigen::VectorXd nll_diag_mean_per_step() const;  // (H)
  Eigen::VectorXd rmse_per_step() const;           // (H) sqrt(mean over trials and dims)
};

// The checks score_prediction and score_calibration share: H >= 1, every step non-empty with
// dim = n_x, at least one test trial, each of at least H + 1 rows. False with a one-line *error.
bool check_prediction_shape(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                            std::string* error);

// Scores `steps` (H + 1 mixtures, steps[0] = p(x_0), not scored) against every trial of `test`.
// Each trial needs at least H + 1 rows (rows beyond H are ignored) and n_x = dim. False with a
// one-line *error otherwise.
bool score_prediction(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                      PredictionScores* scores, std::string* error);

// Mean, median and population std of all entries.
double matrix_mean(const Eigen::MatrixXd& values);
double matrix_median(const Eigen::MatrixXd& values);
double matrix_std(const Eigen::MatrixXd& values);

}  // namespace hgp
