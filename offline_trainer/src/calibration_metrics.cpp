// calibration_metrics.cpp - marginal mixture CDF, quantiles by bisection, coverage, PIT, CRPS.
#include "calibration_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hgp {

const std::array<double, kSigmaLevelCount> kSigmaLevels = {std::erf(1 / std::sqrt(2.0)),
                                                           std::erf(2 / std::sqrt(2.0)),
                                                           std::erf(3 / std::sqrt(2.0))};

namespace {

constexpr double kSqrt2OverPi = 0.79788456080286535587989211986876;

double matrices_mean(const std::vector<Eigen::MatrixXd>& m) {
  double sum = 0, count = 0;
  for (const Eigen::MatrixXd& x : m) {
    sum += x.sum();
    count += double(x.size());
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

double single_mean(const std::vector<Eigen::MatrixXd>& m, int dim) {
  return dim >= 0 && dim < int(m.size()) && m[dim].size() ? m[dim].mean()
                                                           : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

MarginalMixture marginal_mixture(const GaussianMixture& mixture, int dim) {
  MarginalMixture m;
  double total = 0;
  for (int k = 0; k < mixture.size(); ++k)
    if (mixture.weight[k] > 0) total += mixture.weight[k];
  for (int k = 0; k < mixture.size(); ++k) {
    if (!(mixture.weight[k] > 0)) continue;
    m.weight.push_back(mixture.weight[k] / total);
    m.mean.push_back(mixture.mean[k][dim]);
    m.sd.push_back(std::sqrt(std::max(mixture.cov[k](dim, dim), 0.0)));
  }
  return m;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double expected_abs_normal(double mean, double sd) {
  if (!(sd > 0)) return std::fabs(mean);
  return sd * kSqrt2OverPi * std::exp(-0.5 * (mean / sd) * (mean / sd)) +
         mean * (1 - 2 * normal_cdf(-mean / sd));
}

double mixture_cdf(const MarginalMixture& m, double y) {
  double f = 0;
  for (size_t k = 0; k < m.weight.size(); ++k)
    f += m.weight[k] * (m.sd[k] > 0 ? normal_cdf((y - m.mean[k]) / m.sd[k]) : (y >= m.mean[k] ? 1.0 : 0.0));
  return std::min(f, 1.0);
}

double mixture_quantile(const MarginalMixture& m, double q) {
  if (m.weight.empty()) return std::numeric_limits<double>::quiet_NaN();
  // 40 sd beyond the outermost components the CDF is 0 or 1 to double precision.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t k = 0; k < m.weight.size(); ++k) {
    lo = std::min(lo, m.mean[k] - 40 * m.sd[k]);
    hi = std::max(hi, m.mean[k] + 40 * m.sd[k]);
  }
  for (int i = 0; i < 200 && hi - lo > 1e-13 * std::max(1.0, std::fabs(lo) + std::fabs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mixture_cdf(m, mid) < q) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

std::pair<double, double> central_interval(const MarginalMixture& m, double p) {
  return {mixture_quantile(m, 0.5 * (1 - p)), mixture_quantile(m, 0.5 * (1 + p))};
}

double mixture_crps(const MarginalMixture& m, double y) {
  const size_t K = m.weight.size();
  double first = 0, second = 0;
  for (size_t i = 0; i < K; ++i) {
    first += m.weight[i] * expected_abs_normal(m.mean[i] - y, m.sd[i]);
    for (size_t j = 0; j < K; ++j)
      second += m.weight[i] * m.weight[j] *
                expected_abs_normal(m.mean[i] - m.mean[j], std::hypot(m.sd[i], m.sd[j]));
  }
  return first - 0.5 * second;
}

double CalibrationScores::coverage(int level) const { return matrices_mean(inside[level]); }
double CalibrationScores::coverage(int level, int dim) const { return single_mean(inside[level], dim); }
double CalibrationScores::crps_mean() const { return matrices_mean(crps); }
double CalibrationScores::crps_mean(int dim) const { return single_mean(crps, dim); }

std::vector<double> CalibrationScores::pit_histogram(int bins, int dim) const {
  std::vector<double> h(std::max(bins, 1), 0.0);
  double count = 0;
  for (int d = 0; d < int(pit.size()); ++d) {
    if (dim >= 0 && d != dim) continue;
    for (Eigen::Index i = 0; i < pit[d].size(); ++i) {
      const int b = std::min(int(pit[d].data()[i] * bins), bins - 1);
      h[std::max(b, 0)] += 1;
      count += 1;
    }
  }
  if (count > 0)
    for (double& x : h) x /= count;
  return h;
}

double CalibrationScores::coverage_from_pit(double p) const {
  double in = 0, count = 0;
  for (const Eigen::MatrixXd& u : pit) {
    in += ((u.array() - 0.5).abs() <= 0.5 * p).cast<double>().sum();
    count += double(u.size());
  }
  return count > 0 ? in / count : std::numeric_limits<double>::quiet_NaN();
}

bool score_calibration(const std::vector<GaussianMixture>& steps, const TrialSet& test,
                       CalibrationScores* scores, std::string* error) {
  if (!check_prediction_shape(steps, test, error)) return false;
  const int horizon = static_cast<int>(steps.size()) - 1;
  CalibrationScores s;
  s.n_trials = static_cast<int>(test.trials.size());
  s.horizon = horizon;
  s.n_x = test.n_x;
  s.pit.assign(s.n_x, Eigen::MatrixXd(s.n_trials, horizon));
  s.crps.assign(s.n_x, Eigen::MatrixXd(s.n_trials, horizon));
  for (auto& level : s.inside) level.assign(s.n_x, Eigen::MatrixXd(s.n_trials, horizon));
  for (int t = 1; t <= horizon; ++t)
    for (int d = 0; d < s.n_x; ++d) {
      const MarginalMixture m = marginal_mixture(steps[t], d);
      if (m.weight.empty()) {
        *error = "predicted step " + std::to_string(t) + " has no component of positive weight";
        return false;
      }
      std::array<std::pair<double, double>, kSigmaLevelCount> interval;
      for (int l = 0; l < kSigmaLevelCount; ++l) interval[l] = central_interval(m, kSigmaLevels[l]);
      for (int r = 0; r < s.n_trials; ++r) {
        const double y = test.trials[r].X(t, d);
        s.pit[d](r, t - 1) = mixture_cdf(m, y);
        s.crps[d](r, t - 1) = mixture_crps(m, y);
        for (int l = 0; l < kSigmaLevelCount; ++l)
          s.inside[l][d](r, t - 1) = y >= interval[l].first && y <= interval[l].second ? 1.0 : 0.0;
      }
    }
  for (const Eigen::MatrixXd& c : s.crps)
    if (!c.allFinite()) {
      *error = "a CRPS is not finite (a NaN mean or variance in the prediction)";
      return false;
    }
  *scores = std::move(s);
  return true;
}

CalibrationScores pool_calibration(const std::vector<const CalibrationScores*>& parts) {
  CalibrationScores p;
  if (parts.empty()) return p;
  p.n_trials = parts[0]->n_trials;
  p.n_x = parts[0]->n_x;
  for (const CalibrationScores* s : parts) p.horizon += s->horizon;
  auto join = [&](auto member) {
    std::vector<Eigen::MatrixXd> out(p.n_x, Eigen::MatrixXd(p.n_trials, p.horizon));
    for (int d = 0; d < p.n_x; ++d) {
      int at = 0;
      for (const CalibrationScores* s : parts) {
        out[d].middleCols(at, s->horizon) = member(*s)[d];
        at += s->horizon;
      }
    }
    return out;
  };
  p.pit = join([](const CalibrationScores& s) -> const std::vector<Eigen::MatrixXd>& { return s.pit; });
  p.crps = join([](const CalibrationScores& s) -> const std::vector<Eigen::MatrixXd>& { return s.crps; });
  for (int l = 0; l < kSigmaLevelCount; ++l)
    p.inside[l] = join([l](const CalibrationScores& s) -> const std::vector<Eigen::MatrixXd>& { return s.inside[l]; });
  return p;
}

nlohmann::json calibration_json(const CalibrationScores& s) {
  constexpr int kBins = 10;
  nlohmann::json levels = nlohmann::json::array(), coverage = nlohmann::json::array(),
                 coverage_dim = nlohmann::json::array(), crps_dim = nlohmann::json::array(),
                 pit_dim = nlohmann::json::array();
  for (int l = 0; l < kSigmaLevelCount; ++l) {
    levels.push_back(kSigmaLevels[l]);
    coverage.push_back(s.coverage(l));
    nlohmann::json per = nlohmann::json::array();
    for (int d = 0; d < s.n_x; ++d) per.push_back(s.coverage(l, d));
    coverage_dim.push_back(per);
  }
  for (int d = 0; d < s.n_x; ++d) {
    crps_dim.push_back(s.crps_mean(d));
    pit_dim.push_back(s.pit_histogram(kBins, d));
  }
  nlohmann::json nominal = nlohmann::json::array(), observed = nlohmann::json::array();
  std::vector<double> curve = {0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99};
  for (double p : kSigmaLevels) curve.push_back(p);
  std::sort(curve.begin(), curve.end());
  for (double p : curve) {
    nominal.push_back(p);
    observed.push_back(s.coverage_from_pit(p));
  }
  return {{"levels", levels},
          {"sigmas", {1, 2, 3}},
          {"coverage", coverage},
          {"coverage_per_dim", coverage_dim},
          {"crps_mean", s.crps_mean()},
          {"crps_per_dim", crps_dim},
          {"pit_bins", kBins},
          {"pit_histogram", s.pit_histogram(kBins)},
          {"pit_histogram_per_dim", pit_dim},
          {"curve", {{"nominal", nominal}, {"observed", observed}}},
          {"definitions",
           {{"coverage", "fraction of test states x_t,d (t = 1..H, every trial, seed and dim) inside the "
                         "central interval [F^-1((1-p)/2), F^-1((1+p)/2)] of the predicted mixture's "
                         "marginal F in dim d (bisection on F), p = 0.6827, 0.9545, 0.9973"},
            {"pit", "F(x_t,d), histogram of fractions in equal bins of [0, 1]; uniform if calibrated"},
            {"crps", "closed-form CRPS of the marginal mixture at x_t,d, in the units of dim d; "
                     "crps_mean also averages over dims"},
            {"curve", "observed coverage of the central interval of each nominal probability, from the PIT"}}}};
}

}  // namespace hgp
