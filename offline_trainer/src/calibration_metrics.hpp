// calibration_metrics.hpp - does the predicted mixture's spread match the outcomes? Scored per
// state dimension on the mixture's marginal, for `hgp-train eval` and every baseline alike.
//
// For a predicted step p_t(x) = sum_k w_k N(x; mu_k, Sigma_k) and dimension d, the marginal is
// the 1-D mixture F_d(y) = sum_k w_k Phi((y - mu_kd) / s_kd), s_kd^2 = Sigma_k,dd (weights
// renormalised over the components of positive weight). For each test trial and step 1..H:
//   PIT       u = F_d(x_t,d): uniform on [0, 1] when the outcomes are draws of the prediction;
//   coverage  x_t,d in the central interval [F_d^-1((1 - p) / 2), F_d^-1((1 + p) / 2)] of the
//             mixture itself (found by bisection on F_d, not the moment-matched Gaussian), for
//             p = erf(k / sqrt 2), k = 1, 2, 3 (0.6827, 0.9545, 0.9973);
//   CRPS      int (F_d(y) - 1{y >= x_t,d})^2 dy, in closed form for a Gaussian mixture:
//             sum_i w_i A(mu_i - x, s_i^2) - 1/2 sum_ij w_i w_j A(mu_i - mu_j, s_i^2 + s_j^2),
//             A(m, v) = E|N(m, v)| = sqrt(v) sqrt(2/pi) exp(-m^2 / 2v) + m (1 - 2 Phi(-m/sqrt(v)));
//             in the units of dimension d (lower is better; 0 for a point mass on the outcome).
// Averages are over trials, steps (and seeds when pooled) and, for the headline figures, state
// dimensions; per-dimension figures are kept too (dimensions have different units, so the CRPS
// averaged over dimensions is a summary, not a physical quantity).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mixture_metrics.hpp"
#include "trial_csv.hpp"

namespace hgp {

// Central-interval probabilities of 1, 2 and 3 standard deviations of a Gaussian.
constexpr int kSigmaLevelCount = 3;
extern const std::array<double, kSigmaLevelCount> kSigmaLevels;  // {0.6827.., 0.9545.., 0.9973..}

// One dimension's marginal of a Gaussian mixture; components of weight <= 0 are left out and the
// rest renormalised. A component of zero variance is a point mass.
struct MarginalMixture {
  std::vector<double> weight;  // (K) sum 1
  std::vector<double> mean;    // (K)
  std::vector<double> sd;      // (K) >= 0
};
MarginalMixture marginal_mixture(const GaussianMixture& mixture, int dim);

double normal_cdf(double z);
// E|Y| for Y ~ N(mean, sd^2); |mean| when sd = 0.
double expected_abs_normal(double mean, double sd);

double mixture_cdf(const MarginalMixture& m, double y);
// The q-quantile (0 < q < 1) by bisection on mixture_cdf, to a relative width of ~1e-13.
double mixture_quantile(const MarginalMixture& m, double q);
// The central interval of probability p: [F^-1((1 - p) / 2), F^-1((1 + p) / 2)].
std::pair<double, double> central_interval(const MarginalMixture& m, double p);
// The closed-form CRPS of the marginal at outcome y (see the top of this file).
double mixture_crps(const MarginalMixture& m, double y);

// Calibration of one prediction against a set of test trials (the shapes of PredictionScores).
struct CalibrationScores {
  int n_trials = 0;
  int horizon = 0;  // steps scored, t = 1..H (pooled: H times the number of seeds)
  int n_x = 0;
  std::vector<Eigen::MatrixXd> pit;   // (n_x) of (n_trials x H): F_d(x_t,d)
  std::vector<Eigen::MatrixXd> crps;  // (n_x) of (n_trials x H)
  // inside[l][d](r, t-1) = 1 if x_t,d lies in the central interval of kSigmaLevels[l], else 0.
  std::array<std::vector<Eigen::MatrixXd>, kSigmaLevelCount> inside;

  double coverage(int level) const;           // mean over dims, trials, steps
  double coverage(int level, int dim) const;  // mean over trials, steps
  double crps_mean() const;                   // mean over dims, trials, steps
  double crps_mean(int dim) const;
  // Fractions of PIT values in `bins` equal bins of [0, 1] (1 goes to the last), pooled over
  // dims (dim = -1) or for one dim; they sum to 1.
  std::vector<double> pit_histogram(int bins, int dim = -1) const;
  // Fraction of PIT values with |u - 1/2| <= p / 2, pooled over dims: the coverage of the
  // central interval of probability p, for any p (the calibration curve).
  double coverage_from_pit(double p) const;
};

// Scores steps[1..H] (steps[0] = p(x_0) is not scored) against every trial; the same checks and
// one-line *errors as score_prediction.
bool score_calibration(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                       CalibrationScores* scores, std::string* error);

// The scores of several predictions of the same test trials side by side (columns appended).
CalibrationScores pool_calibration(const std::vector<const CalibrationScores*>& parts);

// The JSON block of a report: levels, coverage (pooled and per dim), PIT histogram (10 bins,
// pooled and per dim), CRPS (pooled and per dim), the calibration curve (nominal, observed).
nlohmann::json calibration_json(const CalibrationScores& scores);

}  // namespace hgp
