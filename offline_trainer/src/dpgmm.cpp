// Variational DPGMM: a line-by-line port of sklearn's BayesianGaussianMixture for the
// 'dirichlet_process' weight prior and 'full' covariances (see dpgmm.hpp). Comments name the
// sklearn function each piece reproduces.
#include "dpgmm.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

#include <math.h>  // lgamma_r: std::lgamma writes the global signgam, a data race across threads

#include "parallel_for.hpp"
#include "seed_mix.hpp"

namespace hgp {

double digamma(double x) {
  // Recurrence psi(x) = psi(x + 1) - 1/x up to x >= 10, then the asymptotic series, whose
  // first omitted term is below 1e-16 there.
  double result = 0.0;
  while (x < 10.0) {
    result -= 1.0 / x;
    x += 1.0;
  }
  const double f = 1.0 / (x * x);
  const double series =
      f * (1.0 / 12 - f * (1.0 / 120 - f * (1.0 / 252 - f * (1.0 / 240 - f * (1.0 / 132 - f * (691.0 / 32760 - f / 12))))));
  return result + std::log(x) - 0.5 / x - series;
}

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
const double kLog2 = std::log(2.0);
// As sklearn computes it (np.log(2 * np.pi)): one ulp below numeric_constants.hpp's kLog2Pi.
const double kSklearnLog2Pi = std::log(2.0 * M_PI);

double log_gamma(double x) {
  int sign = 0;
  return lgamma_r(x, &sign);
}

double log_beta(double a, double b) { return log_gamma(a) + log_gamma(b) - log_gamma(a + b); }

// Uniform in [0, 1) from the 53 high bits: identical on every platform, unlike
// std::uniform_real_distribution.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// ---------------------------------------------------------------------------------------------
// k-means (sklearn.cluster.KMeans with n_init=1, algorithm='lloyd'): initial hard labels.

// Squared distances between the columns of `points` (d x N) and `centers` (d x K): N x K.
void squared_distances(const Eigen::MatrixXd& points, const Eigen::VectorXd& point_sq_norms,
                       const Eigen::MatrixXd& centers, Eigen::MatrixXd* out) {
  const Eigen::VectorXd center_sq_norms = centers.colwise().squaredNorm().transpose();
  out->noalias() = -2.0 * points.transpose() * centers;
  out->colwise() += point_sq_norms;
  out->rowwise() += center_sq_norms.transpose();
  *out = out->cwiseMax(0.0);  // the expansion can go slightly negative
}

// sklearn.cluster._kmeans._kmeans_plusplus: greedy k-means++ with 2 + log(K) local trials.
Eigen::MatrixXd kmeans_plusplus(const Eigen::MatrixXd& points, const Eigen::VectorXd& point_sq_norms, int n_clusters,
                                std::mt19937_64& rng) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(points.cols());
  const int n_local_trials = 2 + static_cast<int>(std::log(static_cast<double>(n_clusters)));
  Eigen::MatrixXd centers(d, n_clusters);

  const int first = std::min(n - 1, static_cast<int>(uniform01(rng) * n));
  centers.col(0) = points.col(first);
  Eigen::VectorXd closest_sq = (points.colwise() - points.col(first)).colwise().squaredNorm().transpose();
  double potential = closest_sq.sum();

  std::vector<double> cumulative(n);
  Eigen::MatrixXd candidates(d, n_local_trials);
  std::vector<int> candidate_ids(n_local_trials);
  Eigen::MatrixXd candidate_sq;
  for (int c = 1; c < n_clusters; ++c) {
    std::partial_sum(closest_sq.data(), closest_sq.data() + n, cumulative.begin());
    for (int trial = 0; trial < n_local_trials; ++trial) {
      const double target = uniform01(rng) * potential;
      const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), target);  // np.searchsorted
      candidate_ids[trial] = std::min(n - 1, static_cast<int>(it - cumulative.begin()));
      candidates.col(trial) = points.col(candidate_ids[trial]);
    }
    squared_distances(points, point_sq_norms, candidates, &candidate_sq);  // N x trials
    int best_trial = 0;
    double best_potential = std::numeric_limits<double>::infinity();
    for (int trial = 0; trial < n_local_trials; ++trial) {
      const double trial_potential = candidate_sq.col(trial).cwiseMin(closest_sq).sum();
      if (trial_potential < best_potential) {
        best_potential = trial_potential;
        best_trial = trial;
      }
    }
    closest_sq = closest_sq.cwiseMin(candidate_sq.col(best_trial));
    potential = best_potential;
    centers.col(c) = candidates.col(best_trial);
  }
  return centers;
}

// Nearest centre of every point (ties to the lower index); returns the squared distances too.
void assign_labels(const Eigen::MatrixXd& points, const Eigen::VectorXd& point_sq_norms, const Eigen::MatrixXd& centers,
                   Eigen::MatrixXd* distances, std::vector<int>* labels) {
  squared_distances(points, point_sq_norms, centers, distances);
  const Eigen::Index n = points.cols();
  labels->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = 0;
    distances->row(i).minCoeff(&best);
    (*labels)[i] = static_cast<int>(best);
  }
}

// Lloyd iterations; an empty cluster takes the point farthest from its own centre
// (sklearn _relocate_empty_clusters_dense).
std::vector<int> kmeans_labels(const Eigen::MatrixXd& points, int n_clusters, int max_iter, double relative_tol,
                               std::mt19937_64& rng) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(points.cols());
  const Eigen::VectorXd point_sq_norms = points.colwise().squaredNorm().transpose();
  const Eigen::VectorXd column_mean = points.rowwise().mean();
  const double tol = relative_tol * (points.colwise() - column_mean).rowwise().squaredNorm().sum() / (d * double(n));

  Eigen::MatrixXd centers = kmeans_plusplus(points, point_sq_norms, n_clusters, rng);
  Eigen::MatrixXd distances;
  std::vector<int> labels, previous_labels;
  bool strict_convergence = false;
  for (int iter = 0; iter < max_iter; ++iter) {
    assign_labels(points, point_sq_norms, centers, &distances, &labels);

    std::vector<int> counts(n_clusters, 0);
    for (int label : labels) ++counts[label];
    std::vector<int> empty;
    for (int k = 0; k < n_clusters; ++k)
      if (counts[k] == 0) empty.push_back(k);
    std::vector<int> relabelled = labels;
    if (!empty.empty()) {
      std::vector<int> order(n);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return distances(a, labels[a]) > distances(b, labels[b]); });
      for (size_t e = 0; e < empty.size() && e < order.size(); ++e) relabelled[order[e]] = empty[e];
    }
    Eigen::MatrixXd new_centers = Eigen::MatrixXd::Zero(d, n_clusters);
    std::vector<int> new_counts(n_clusters, 0);
    for (int i = 0; i < n; ++i) {
      new_centers.col(relabelled[i]) += points.col(i);
      ++new_counts[relabelled[i]];
    }
    for (int k = 0; k < n_clusters; ++k)
      if (new_counts[k] > 0) new_centers.col(k) /= new_counts[k];
      else new_centers.col(k) = centers.col(k);

    if (labels == previous_labels) {
      strict_convergence = true;
      break;
    }
    const double shift = (new_centers - centers).squaredNorm();
    centers.swap(new_centers);
    if (shift <= tol) break;
    previous_labels = labels;
  }
  if (!strict_convergence) assign_labels(points, point_sq_norms, centers, &distances, &labels);
  return labels;
}

// ---------------------------------------------------------------------------------------------
// Variational posterior and its updates.

struct Prior {
  double alpha = 0.1;           // weight_concentration_prior_
  double mean_precision = 1.0;  // mean_precision_prior_ (beta0)
  double dof = 0.0;             // degrees_of_freedom_prior_ (nu0)
  Eigen::VectorXd mean;         // mean_prior_ (m0), d
  Eigen::MatrixXd covariance;   // covariance_prior_, d x d
  double reg_covar = 1e-6;
};

struct Posterior {
  Eigen::VectorXd concentration_a;  // weight_concentration_[0], K
  Eigen::VectorXd concentration_b;  // weight_concentration_[1], K
  Eigen::VectorXd mean_precision;   // mean_precision_ (beta), K
  Eigen::MatrixXd means;            // means_, d x K (component k = column k)
  Eigen::VectorXd dof;              // degrees_of_freedom_ (nu), K
  // Whitening factors W_k = L_k^-1 with L_k L_k^T = covariances_[k], stacked: rows k*d..k*d+d-1
  // hold W_k (sklearn's precisions_cholesky_[k] is W_k^T). (K*d x d)
  Eigen::MatrixXd whitening;
  Eigen::VectorXd log_det_precision_chol;  // log det W_k = -sum log diag L_k (_compute_log_det_cholesky)
};

// Responsibilities below this are left out of the M-step sums (N_k itself is summed in full).
// What they would add is at most N * 1e-20 * max |x|^2 to quantities whose prior part is O(1)
// on standardised data, i.e. rounding level, while skipping them avoids subnormal arithmetic
// and, with well-separated modes, most of the work, with identical labels and iteration
// counts (BENCHMARKS.md section 12).
constexpr double kNegligibleResponsibility = 1e-20;

// Lower Cholesky factor of a component covariance; on failure adds escalating jitter (counted).
bool cholesky_with_repair(Eigen::MatrixXd covariance, Eigen::MatrixXd* chol, int* repairs) {
  double jitter = 1e-10 * std::max(covariance.diagonal().cwiseAbs().mean(), std::numeric_limits<double>::min());
  for (int attempt = 0; attempt < 16; ++attempt) {
    Eigen::LLT<Eigen::MatrixXd> llt(covariance);
    if (llt.info() == Eigen::Success) {
      *chol = llt.matrixL();
      if (chol->allFinite() && chol->diagonal().minCoeff() > 0.0) return true;
    }
    covariance.diagonal().array() += jitter;
    jitter *= 10.0;
    ++*repairs;
  }
  return false;
}

// BayesianGaussianMixture._m_step (and _initialize, which is the same from hard labels):
// _estimate_gaussian_parameters, then _estimate_weights, _estimate_means, _estimate_wishart_full.
bool m_step(const Eigen::MatrixXd& points, const Eigen::MatrixXd& resp, const Prior& prior, int threads,
            Posterior* post, int* repairs) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(points.cols());
  const int n_components = static_cast<int>(resp.cols());
  const Eigen::VectorXd nk = (resp.colwise().sum().transpose().array() + 10.0 * kEps).matrix();

  // Stick-breaking Beta posteriors: a_k = 1 + N_k, b_k = alpha + sum_{j>k} N_j.
  post->concentration_a = (1.0 + nk.array()).matrix();
  post->concentration_b.resize(n_components);
  double tail = 0.0;
  for (int k = n_components - 1; k >= 0; --k) {
    post->concentration_b(k) = prior.alpha + tail;
    tail += nk(k);
  }
  post->mean_precision = (prior.mean_precision + nk.array()).matrix();
  post->dof = (prior.dof + nk.array()).matrix();
  post->means.resize(d, n_components);
  post->whitening.resize(static_cast<Eigen::Index>(n_components) * d, d);
  post->log_det_precision_chol.resize(n_components);

  std::vector<int> component_repairs(n_components, 0);
  std::vector<char> component_ok(n_components, 0);
  struct Scratch {
    Eigen::MatrixXd active_points;  // d x (samples with non-negligible r_nk)
    Eigen::VectorXd active_resp;
    Eigen::MatrixXd sample_cov, covariance, chol;
  };
  std::vector<Scratch> scratch(std::max(1, std::min(threads, n_components)));
  parallel_for(size_t(n_components), threads, [&](size_t component, int thread) {
    const int k = int(component);
    Scratch& w = scratch[thread];
    w.active_points.resize(d, n);
    w.active_resp.resize(n);
    int active = 0;
    for (int i = 0; i < n; ++i) {
      const double r = resp(i, k);
      if (r > kNegligibleResponsibility) {
        w.active_points.col(active) = points.col(i);
        w.active_resp(active) = r;
        ++active;
      }
    }
    auto sample_points = w.active_points.leftCols(active);
    auto sample_resp = w.active_resp.head(active);
    const Eigen::VectorXd xk = sample_points * sample_resp / nk(k);

    // _estimate_gaussian_covariances_full: sum_i r_ik (x_i - xk)(x_i - xk)^T / N_k + reg I.
    sample_points.colwise() -= xk;
    w.sample_cov.noalias() =
        (sample_points.array().rowwise() * sample_resp.transpose().array()).matrix() * sample_points.transpose();
    w.sample_cov /= nk(k);
    w.sample_cov.diagonal().array() += prior.reg_covar;

    post->means.col(k) = (prior.mean_precision * prior.mean + nk(k) * xk) / post->mean_precision(k);
    const Eigen::VectorXd diff = xk - prior.mean;
    w.covariance = prior.covariance + nk(k) * w.sample_cov +
                   (nk(k) * prior.mean_precision / post->mean_precision(k)) * (diff * diff.transpose());
    w.covariance /= post->dof(k);
    w.covariance = 0.5 * (w.covariance + w.covariance.transpose());  // exact symmetry for the factorisation
    if (!cholesky_with_repair(w.covariance, &w.chol, &component_repairs[k])) return;
    component_ok[k] = 1;
    post->log_det_precision_chol(k) = -w.chol.diagonal().array().log().sum();
    post->whitening.middleRows(static_cast<Eigen::Index>(k) * d, d) =
        w.chol.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
  });
  bool ok = true;
  for (int k = 0; k < n_components; ++k) {
    *repairs += component_repairs[k];
    ok = ok && component_ok[k];
  }
  return ok;
}

// _estimate_log_weights for the Dirichlet process.
Eigen::VectorXd expected_log_weights(const Posterior& post) {
  const Eigen::Index n_components = post.concentration_a.size();
  Eigen::VectorXd log_weights(n_components);
  double stick_remainder = 0.0;  // sum_{j<k} E[log(1 - v_j)]
  for (Eigen::Index k = 0; k < n_components; ++k) {
    const double digamma_sum = digamma(post.concentration_a(k) + post.concentration_b(k));
    log_weights(k) = digamma(post.concentration_a(k)) - digamma_sum + stick_remainder;
    stick_remainder += digamma(post.concentration_b(k)) - digamma_sum;
  }
  return log_weights;
}

// _estimate_weighted_log_prob = _estimate_log_prob + _estimate_log_weights: N x K.
// The Mahalanobis terms |W_k (x - mu_k)|^2 come from one product of all stacked W_k with a
// block of samples (as sklearn's X @ prec_chol - mu @ prec_chol), in blocks to bound memory.
void weighted_log_prob(const Eigen::MatrixXd& points, const Posterior& post, int threads, Eigen::MatrixXd* out) {
  const int d = static_cast<int>(points.rows());
  const Eigen::Index n = points.cols();
  const int n_components = static_cast<int>(post.means.cols());
  const Eigen::VectorXd log_weights = expected_log_weights(post);
  Eigen::VectorXd offset(n_components);
  Eigen::MatrixXd whitened_means(d, n_components);
  for (int k = 0; k < n_components; ++k) {
    double log_lambda = d * kLog2;
    for (int j = 0; j < d; ++j) log_lambda += digamma(0.5 * (post.dof(k) - j));
    offset(k) = post.log_det_precision_chol(k) - 0.5 * d * kSklearnLog2Pi - 0.5 * d * std::log(post.dof(k)) +
                0.5 * (log_lambda - d / post.mean_precision(k)) + log_weights(k);
    whitened_means.col(k) = post.whitening.middleRows(static_cast<Eigen::Index>(k) * d, d) * post.means.col(k);
  }
  out->resize(n, n_components);
  constexpr Eigen::Index kBlock = 512;
  const int blocks = static_cast<int>((n + kBlock - 1) / kBlock);
  std::vector<Eigen::MatrixXd> whitened(std::max(1, std::min(threads, blocks)));
  parallel_for(size_t(blocks), threads, [&](size_t block_index, int thread) {
    const Eigen::Index block = Eigen::Index(block_index);
    const Eigen::Index start = block * kBlock;
    const Eigen::Index count = std::min(kBlock, n - start);
    whitened[thread].noalias() = post.whitening * points.middleCols(start, count);  // (K*d x count)
    for (int k = 0; k < n_components; ++k)
      out->block(start, k, count, 1) =
          (offset(k) - 0.5 * (whitened[thread].middleRows(static_cast<Eigen::Index>(k) * d, d).colwise() -
                              whitened_means.col(k))
                                 .colwise()
                                 .squaredNorm()
                                 .array())
              .matrix()
              .transpose();
  });
}

// _e_step: log responsibilities (N x K), row-normalised by logsumexp.
void e_step(const Eigen::MatrixXd& points, const Posterior& post, int threads, Eigen::MatrixXd* log_resp) {
  weighted_log_prob(points, post, threads, log_resp);
  // Column-wise (the matrix is column-major), so the exponentials vectorise.
  const Eigen::VectorXd row_max = log_resp->rowwise().maxCoeff();
  const Eigen::VectorXd row_sum = (log_resp->colwise() - row_max).array().exp().matrix().rowwise().sum();
  log_resp->colwise() -= (row_max.array() + row_sum.array().log()).matrix();
}

// _compute_lower_bound (full covariances, Dirichlet process), with the E-step's log_resp (and
// resp = exp(log_resp)) and the parameters after the M-step, in sklearn's units (summed over samples, constants dropped).
double lower_bound(const Eigen::MatrixXd& log_resp, const Eigen::MatrixXd& resp, const Posterior& post) {
  const int d = static_cast<int>(post.means.rows());
  const Eigen::Index n_components = post.means.cols();
  const double entropy_term = -(resp.array() * log_resp.array()).sum();  // -sum r log r, r = exp(log r)
  double log_wishart = 0.0, log_norm_weight = 0.0, log_mean_precision = 0.0;
  for (Eigen::Index k = 0; k < n_components; ++k) {
    const double nu = post.dof(k);
    const double log_det_chol = post.log_det_precision_chol(k) - 0.5 * d * std::log(nu);
    double gamma_sum = 0.0;
    for (int j = 0; j < d; ++j) gamma_sum += log_gamma(0.5 * (nu - j));
    log_wishart += -(nu * log_det_chol + nu * d * 0.5 * kLog2 + gamma_sum);  // _log_wishart_norm
    log_norm_weight -= log_beta(post.concentration_a(k), post.concentration_b(k));
    log_mean_precision += std::log(post.mean_precision(k));
  }
  return entropy_term - log_wishart - log_norm_weight - 0.5 * d * log_mean_precision;
}

struct RunOutput {
  DpgmmRun run;
  Posterior posterior;
  int repairs = 0;
  bool ok = false;
  std::string error;
};

// One initialisation of BaseMixture.fit_predict's loop.
void fit_one(const Eigen::MatrixXd& points, const Prior& prior, const DpgmmOptions& options, std::uint64_t seed,
             RunOutput* out) {
  const Eigen::Index n = points.cols();
  out->run.seed = seed;
  std::mt19937_64 rng(seed);
  const std::vector<int> init_labels =
      options.initial_labels.empty()
          ? kmeans_labels(points, options.kmax, options.kmeans_max_iter, options.kmeans_tol, rng)
          : options.initial_labels;
  Eigen::MatrixXd resp = Eigen::MatrixXd::Zero(n, options.kmax);
  for (Eigen::Index i = 0; i < n; ++i) resp(i, init_labels[i]) = 1.0;

  const int threads = std::max(1, options.threads);
  Eigen::MatrixXd log_resp;
  if (!m_step(points, resp, prior, threads, &out->posterior, &out->repairs)) {
    out->error = "a component covariance is not positive definite even with jitter (degenerate data?)";
    return;
  }
  double bound = -std::numeric_limits<double>::infinity();
  for (int iter = 1; iter <= options.max_iter; ++iter) {
    const double previous = bound;
    e_step(points, out->posterior, threads, &log_resp);
    resp = log_resp.array().exp().matrix();
    if (!m_step(points, resp, prior, threads, &out->posterior, &out->repairs)) {
      out->error = "a component covariance is not positive definite even with jitter (degenerate data?)";
      return;
    }
    bound = lower_bound(log_resp, resp, out->posterior);
    if (!std::isfinite(bound)) {
      out->error = "the lower bound became non-finite at iteration " + std::to_string(iter);
      return;
    }
    out->run.lower_bound_history.push_back(bound);
    if (std::abs(bound - previous) < options.tol) {
      out->run.converged = true;
      break;
    }
  }
  out->ok = true;
}

bool fail_dpgmm(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "dpgmm: " + message;
  return false;
}

}  // namespace

bool fit_dpgmm(const Eigen::MatrixXd& data, const DpgmmOptions& options, DpgmmResult* result, std::string* error) {
  *result = DpgmmResult();
  const Eigen::Index n = data.rows();
  if (options.kmax < 1) return fail_dpgmm(error, "kmax must be >= 1");
  if (!(options.alpha > 0.0)) return fail_dpgmm(error, "alpha must be > 0");
  if (options.max_iter < 1 || options.n_init < 1) return fail_dpgmm(error, "max_iter and n_init must be >= 1");
  if (!(options.tol >= 0.0) || !(options.reg_covar >= 0.0)) return fail_dpgmm(error, "tol and reg_covar must be >= 0");
  if (n < 2 || n < options.kmax)
    return fail_dpgmm(error, std::to_string(n) + " samples; at least max(2, kmax = " + std::to_string(options.kmax) +
                           ") are needed");
  if (data.cols() < 1) return fail_dpgmm(error, "data have no columns");
  if (!data.allFinite()) return fail_dpgmm(error, "data contain NaN or Inf");
  if (!options.initial_labels.empty()) {
    if (static_cast<Eigen::Index>(options.initial_labels.size()) != n)
      return fail_dpgmm(error, "initial_labels has " + std::to_string(options.initial_labels.size()) + " entries for " +
                             std::to_string(n) + " samples");
    for (int label : options.initial_labels)
      if (label < 0 || label >= options.kmax) return fail_dpgmm(error, "initial label outside 0..kmax-1");
  }

  // Standardise, dropping zero-variance columns (nothing to cluster on, singular prior).
  const Eigen::RowVectorXd mean = data.colwise().mean();
  const Eigen::RowVectorXd std_dev =
      ((data.rowwise() - mean).colwise().squaredNorm() / static_cast<double>(n)).cwiseSqrt();
  for (Eigen::Index c = 0; c < data.cols(); ++c)
    if (std_dev(c) > 16.0 * kEps * std::abs(mean(c)) && std_dev(c) > 0.0)
      result->kept_columns.push_back(static_cast<int>(c));
  if (result->kept_columns.empty()) return fail_dpgmm(error, "every column is constant");
  const int d = static_cast<int>(result->kept_columns.size());
  result->column_mean = Eigen::VectorXd::Zero(d);
  result->column_scale = Eigen::VectorXd::Ones(d);
  Eigen::MatrixXd points(d, n);  // d x N: one sample per column, cache-friendly per component
  for (int j = 0; j < d; ++j) {
    const int c = result->kept_columns[j];
    if (options.standardize) {
      result->column_mean(j) = mean(c);
      result->column_scale(j) = std_dev(c);
    }
    points.row(j) = ((data.col(c).array() - result->column_mean(j)) / result->column_scale(j)).matrix().transpose();
  }

  // sklearn's default priors (_check_parameters).
  Prior prior;
  prior.alpha = options.alpha;
  prior.mean_precision = 1.0;
  prior.dof = d;
  prior.mean = points.rowwise().mean();
  const Eigen::MatrixXd centered = points.colwise() - prior.mean;
  prior.covariance = centered * centered.transpose() / static_cast<double>(n - 1);  // np.cov
  prior.reg_covar = options.reg_covar;

  // Initialisations one after another, each spread over the threads (E-step by sample blocks,
  // M-step by component); each has its own stream, so nothing depends on the thread count.
  std::vector<RunOutput> outputs(options.n_init);
  std::uint64_t seed_state = options.seed;
  for (auto& output : outputs) fit_one(points, prior, options, splitmix64(&seed_state), &output);

  int best = -1;
  double best_bound = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < options.n_init; ++i) {
    RunOutput& output = outputs[i];
    result->covariance_repairs += output.repairs;
    if (!output.ok) return fail_dpgmm(error, "initialisation " + std::to_string(i) + ": " + output.error);
    const double bound = output.run.lower_bound_history.back();
    if (best < 0 || bound > best_bound) {
      best = i;
      best_bound = bound;
    }
    result->runs.push_back(std::move(output.run));
  }
  result->best_run = best;
  result->lower_bound = best_bound;

  // Final E-step with the best parameters; hard labels renumbered by first appearance.
  const Posterior& post = outputs[best].posterior;
  Eigen::MatrixXd log_resp;
  e_step(points, post, std::max(1, options.threads), &log_resp);
  std::vector<int> cluster_of_component(options.kmax, -1);
  result->labels.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index component = 0;
    log_resp.row(i).maxCoeff(&component);  // first maximum, as np.argmax
    if (cluster_of_component[component] < 0) {
      cluster_of_component[component] = result->n_clusters++;
      result->component_of_cluster.push_back(static_cast<int>(component));
    }
    result->labels[i] = cluster_of_component[component];
  }

  // Posterior mean weights (BayesianGaussianMixture._set_parameters), per cluster.
  const Eigen::VectorXd& a = post.concentration_a;
  const Eigen::VectorXd& b = post.concentration_b;
  Eigen::VectorXd weights(options.kmax);
  double remaining = 1.0;
  for (int k = 0; k < options.kmax; ++k) {
    weights(k) = a(k) / (a(k) + b(k)) * remaining;
    remaining *= b(k) / (a(k) + b(k));
  }
  weights /= weights.sum();
  result->log_responsibility.resize(n, result->n_clusters);
  result->cluster_weight.resize(result->n_clusters);
  for (int c = 0; c < result->n_clusters; ++c) {
    result->log_responsibility.col(c) = log_resp.col(result->component_of_cluster[c]);
    result->cluster_weight(c) = weights(result->component_of_cluster[c]);
  }
  return true;
}

Eigen::MatrixXd clustering_input(const TrialSet& set) {
  const bool use_features = set.n_f > 0;
  Eigen::MatrixXd stacked(set.total_steps(), use_features ? set.n_f : set.n_x);
  Eigen::Index row = 0;
  for (const Trial& trial : set.trials) {
    stacked.middleRows(row, trial.steps()) = use_features ? trial.F : trial.X;
    row += trial.steps();
  }
  return stacked;
}

std::vector<int> trial_lengths(const TrialSet& set) {
  std::vector<int> lengths;
  lengths.reserve(set.trials.size());
  for (const Trial& trial : set.trials) lengths.push_back(trial.steps());
  return lengths;
}

}  // namespace hgp
