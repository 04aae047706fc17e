// DPGMM: recovery of seeded synthetic mixtures, monotone lower bound, determinism, and an oracle
// comparison with Debian's python3-sklearn BayesianGaussianMixture on the same data.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cluster_metrics.hpp"
#include "data_files.hpp"
#include "dpgmm.hpp"
#include "label_postprocess.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

// Standard normal from a platform-independent stream (std::normal_distribution is not).
double standard_normal(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
  const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

struct Mixture {
  Eigen::MatrixXd data;    // (N x d), clusters in consecutive blocks (temporal order)
  std::vector<int> truth;  // (N) block index
};

// `clusters` Gaussian blobs of `per_cluster` samples each, with random full covariances
// (A A^T, A = 0.4 G + 0.5 I, G standard normal). Means: the corners of a square of side
// `separation` in 2-D, `separation` times the unit vectors otherwise.
Mixture make_mixture(int dim, int clusters, int per_cluster, double separation, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Mixture mixture;
  mixture.data.resize(static_cast<Eigen::Index>(clusters) * per_cluster, dim);
  for (int k = 0; k < clusters; ++k) {
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(dim);
    if (dim == 2) {
      mean << separation * (k % 2), separation * (k / 2);
    } else {
      mean(k % dim) = separation;
    }
    Eigen::MatrixXd factor(dim, dim);
    for (Eigen::Index i = 0; i < factor.size(); ++i) factor.data()[i] = 0.4 * standard_normal(rng);
    factor += 0.5 * Eigen::MatrixXd::Identity(dim, dim);
    for (int i = 0; i < per_cluster; ++i) {
      Eigen::VectorXd z(dim);
      for (int j = 0; j < dim; ++j) z(j) = standard_normal(rng);
      mixture.data.row(static_cast<Eigen::Index>(k) * per_cluster + i) = (mean + factor * z).transpose();
      mixture.truth.push_back(k);
    }
  }
  return mixture;
}

hgp::DpgmmResult fit_or_fail(const Eigen::MatrixXd& data, const hgp::DpgmmOptions& options) {
  hgp::DpgmmResult result;
  std::string error;
  INFO(error);
  const bool ok = hgp::fit_dpgmm(data, options, &result, &error);
  INFO("fit_dpgmm: " << error);
  REQUIRE(ok);
  return result;
}

// Every run's bound is non-decreasing up to 1e-9 relative.
void check_monotone(const hgp::DpgmmResult& result) {
  for (const hgp::DpgmmRun& run : result.runs) {
    REQUIRE_FALSE(run.lower_bound_history.empty());
    for (size_t i = 1; i < run.lower_bound_history.size(); ++i) {
      const double previous = run.lower_bound_history[i - 1];
      const double current = run.lower_bound_history[i];
      INFO("iteration " << i << ": " << previous << " -> " << current);
      CHECK(current >= previous - 1e-9 * std::abs(previous));
    }
  }
}

// Labels are 0..K-1 in order of first appearance.
void check_first_appearance_order(const std::vector<int>& labels, int n_clusters) {
  int next = 0;
  for (int label : labels) {
    REQUIRE(label >= 0);
    REQUIRE(label <= next);
    if (label == next) ++next;
  }
  CHECK(next == n_clusters);
}

// Number of clusters holding at least `min_size` samples.
int clusters_with_at_least(const std::vector<int>& labels, int min_size) {
  std::map<int, int> counts;
  for (int label : labels) ++counts[label];
  int big = 0;
  for (const auto& entry : counts) big += entry.second >= min_size;
  return big;
}

// ------------------------------------------------------------------------------------------
// sklearn oracle: runs tests/trainer/sklearn_dpgmm_oracle.py with Debian's interpreter.

// A per-process scratch directory (concurrent runs do not collide), removed at exit.
fs::path dpgmm_scratch_dir() {
  static const hgp_test::TempDir dir("hgp_test_dpgmm");
  return dir.path;
}

void write_matrix_csv(const fs::path& path, const Eigen::MatrixXd& m) {
  std::FILE* file = std::fopen(path.c_str(), "w");
  REQUIRE(file != nullptr);
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::fprintf(file, j + 1 < m.cols() ? "%.17g," : "%.17g\n", m(i, j));
  std::fclose(file);
}

void write_ints(const fs::path& path, const std::vector<int>& values) {
  std::ofstream out(path);
  for (int v : values) out << v << "\n";
}

std::vector<double> read_doubles(const fs::path& path) {
  std::ifstream in(path);
  std::vector<double> values;
  double v;
  while (in >> v) values.push_back(v);
  return values;
}

struct OracleOutput {
  std::vector<int> labels;
  std::vector<double> history;  // only with initial labels
};

OracleOutput run_sklearn(const std::string& name, const Eigen::MatrixXd& data, const hgp::DpgmmOptions& options,
                         const std::vector<int>* initial_labels) {
  const std::string python = HGP_PYTHON3;
  INFO("HGP_PYTHON3 = '" << python << "' (Debian's /usr/bin/python3 with python3-sklearn; scripts/deps.sh)");
  REQUIRE_FALSE(python.empty());
  const fs::path data_path = dpgmm_scratch_dir() / (name + "_data.csv");
  const fs::path labels_path = dpgmm_scratch_dir() / (name + "_sklearn_labels.txt");
  const fs::path history_path = dpgmm_scratch_dir() / (name + "_sklearn_history.txt");
  const fs::path init_path = dpgmm_scratch_dir() / (name + "_init.txt");
  write_matrix_csv(data_path, data);
  std::ostringstream command;
  command.precision(17);
  command << "'" << python << "' '" << hgp::data_file("tests/trainer/sklearn_dpgmm_oracle.py") << "' --data '" << data_path.string()
          << "' --out '" << labels_path.string() << "' --kmax " << options.kmax << " --alpha " << options.alpha
          << " --max-iter " << options.max_iter << " --tol " << options.tol << " --reg-covar " << options.reg_covar
          << " --n-init " << options.n_init << " --seed " << options.seed;
  if (initial_labels != nullptr) {
    write_ints(init_path, *initial_labels);
    command << " --init-labels '" << init_path.string() << "' --history '" << history_path.string() << "'";
  }
  command << " > '" << (dpgmm_scratch_dir() / (name + "_sklearn.log")).string() << "' 2>&1";
  INFO("command: " << command.str());
  REQUIRE(std::system(command.str().c_str()) == 0);
  OracleOutput output;
  for (double v : read_doubles(labels_path)) output.labels.push_back(static_cast<int>(v));
  REQUIRE(static_cast<Eigen::Index>(output.labels.size()) == data.rows());
  if (initial_labels != nullptr) output.history = read_doubles(history_path);
  return output;
}

// Both implementations from the same hard initial labels: the same iterations, bound for bound.
void check_same_trajectory(const std::string& name, const Eigen::MatrixXd& data, hgp::DpgmmOptions options,
                           std::uint64_t label_seed) {
  std::mt19937_64 rng(label_seed);
  std::vector<int> initial(static_cast<size_t>(data.rows()));
  for (int& label : initial) label = static_cast<int>(rng() % static_cast<std::uint64_t>(options.kmax));
  options.initial_labels = initial;
  options.n_init = 1;
  const hgp::DpgmmResult ours = fit_or_fail(data, options);
  const OracleOutput sklearn = run_sklearn(name, data, options, &initial);

  const std::vector<double>& history = ours.lower_bound_history();
  REQUIRE(history.size() == sklearn.history.size());
  double worst = 0.0;
  for (size_t i = 0; i < history.size(); ++i)
    worst = std::max(worst, std::abs(history[i] - sklearn.history[i]) / std::abs(sklearn.history[i]));
  std::printf("[oracle] %s: %zu iterations, bound %.10g (sklearn %.10g), worst relative difference %.2g\n",
              name.c_str(), history.size(), history.back(), sklearn.history.back(), worst);
  CHECK(worst <= 1e-9);
  CHECK(hgp::adjusted_rand_index(ours.labels, sklearn.labels) == 1.0);
}

}  // namespace

// Reference values from scipy.special.digamma (scipy 1.10, Debian 12).
TEST_CASE("dpgmm: digamma matches reference values", "[trainer][dpgmm]") {
  const double euler_gamma = 0.57721566490153286;
  CHECK_THAT(hgp::digamma(1.0), Catch::WithinAbs(-euler_gamma, 1e-15));
  CHECK_THAT(hgp::digamma(0.5), Catch::WithinAbs(-euler_gamma - 2.0 * std::log(2.0), 1e-14));
  CHECK_THAT(hgp::digamma(10.0), Catch::WithinRel(2.251752589066721, 1e-15));  // H_9 - gamma
  CHECK_THAT(hgp::digamma(0.1), Catch::WithinRel(-10.423754940411076, 1e-14));
  CHECK_THAT(hgp::digamma(1234.5), Catch::WithinRel(7.1180162318279985, 1e-15));
}

TEST_CASE("dpgmm: recovers a seeded 2-D mixture", "[trainer][dpgmm]") {
  const Mixture mixture = make_mixture(2, 4, 150, 8.0, 11);
  hgp::DpgmmOptions options;
  options.kmax = 10;
  options.alpha = 0.1;
  options.seed = 3;
  const hgp::DpgmmResult result = fit_or_fail(mixture.data, options);
  const double ari = hgp::adjusted_rand_index(result.labels, mixture.truth);
  std::printf("[dpgmm] 2-D: %d clusters, ARI %.4f vs truth\n", result.n_clusters, ari);
  CHECK(ari >= 0.95);
  CHECK(result.n_clusters == 4);
  check_first_appearance_order(result.labels, result.n_clusters);
  check_monotone(result);
  CHECK(result.runs.size() == 3);
  CHECK(result.lower_bound == result.lower_bound_history().back());
  CHECK(result.log_responsibility.rows() == mixture.data.rows());
  CHECK(result.log_responsibility.cols() == result.n_clusters);
  // The four clusters hold almost all the weight; the remainder sits in the empty components.
  CHECK(result.cluster_weight.sum() <= 1.0 + 1e-12);
  CHECK(result.cluster_weight.sum() >= 0.95);
}

TEST_CASE("dpgmm: recovers a seeded 18-D mixture", "[trainer][dpgmm]") {
  const Mixture mixture = make_mixture(18, 4, 500, 15.0, 5);
  hgp::DpgmmOptions options;
  options.kmax = 10;
  options.alpha = 0.1;
  options.seed = 1;
  const hgp::DpgmmResult result = fit_or_fail(mixture.data, options);
  const double ari = hgp::adjusted_rand_index(result.labels, mixture.truth);
  std::printf("[dpgmm] 18-D: %d clusters (%d with >= 20 points), ARI %.4f vs truth\n", result.n_clusters,
              clusters_with_at_least(result.labels, 20), ari);
  CHECK(ari >= 0.95);
  check_first_appearance_order(result.labels, result.n_clusters);
  check_monotone(result);
  // The variational fit leaves a few tail points in tiny components; the authors' clean-up
  // (minimum cluster size) folds them back, leaving the four modes.
  CHECK(clusters_with_at_least(result.labels, 20) == 4);
  std::vector<int> cleaned = result.labels;
  hgp::LabelPostprocessOptions clean_up;
  clean_up.min_cluster_size = 20;
  hgp::LabelPostprocessReport report;
  std::string error;
  REQUIRE(hgp::postprocess_labels(clean_up, result.log_responsibility, {static_cast<int>(cleaned.size())}, &cleaned,
                                  &report, &error));
  CHECK(report.n_clusters == 4);
  CHECK(hgp::adjusted_rand_index(cleaned, mixture.truth) >= 0.99);
}

TEST_CASE("dpgmm: the lower bound never decreases, also on overlapping clusters", "[trainer][dpgmm]") {
  for (const double separation : {1.0, 3.0}) {
    for (const int dim : {2, 18}) {
      const Mixture mixture = make_mixture(dim, 5, 200, separation, 17 + dim);
      hgp::DpgmmOptions options;
      options.kmax = dim == 2 ? 10 : 15;
      options.n_init = 2;
      options.tol = 1e-6;  // longer runs, more steps to check
      options.max_iter = 300;
      INFO("dim " << dim << ", separation " << separation);
      check_monotone(fit_or_fail(mixture.data, options));
    }
  }
}

TEST_CASE("dpgmm: deterministic for a seed, whatever the thread count", "[trainer][dpgmm]") {
  const Mixture mixture = make_mixture(18, 3, 200, 6.0, 23);
  hgp::DpgmmOptions options;
  options.kmax = 8;
  options.n_init = 3;
  options.seed = 99;
  const hgp::DpgmmResult serial = fit_or_fail(mixture.data, options);
  options.threads = 2;
  const hgp::DpgmmResult parallel = fit_or_fail(mixture.data, options);
  const hgp::DpgmmResult again = fit_or_fail(mixture.data, options);
  CHECK(serial.labels == parallel.labels);
  CHECK(serial.labels == again.labels);
  CHECK(serial.lower_bound == parallel.lower_bound);
  CHECK(serial.best_run == parallel.best_run);
  for (size_t i = 0; i < serial.runs.size(); ++i) {
    CHECK(serial.runs[i].seed == parallel.runs[i].seed);
    CHECK(serial.runs[i].lower_bound_history == parallel.runs[i].lower_bound_history);
  }
  // The best run is the one with the largest final bound.
  for (const hgp::DpgmmRun& run : serial.runs) CHECK(run.lower_bound_history.back() <= serial.lower_bound);
  // A different seed gives different initialisations.
  options.seed = 100;
  CHECK(fit_or_fail(mixture.data, options).runs[0].seed != serial.runs[0].seed);
}

TEST_CASE("dpgmm: zero-variance and collinear columns", "[trainer][dpgmm]") {
  const Mixture mixture = make_mixture(4, 3, 150, 10.0, 31);
  // Column 4 constant (dropped), column 5 = column 0 + column 1 (singular covariance prior).
  Eigen::MatrixXd data(mixture.data.rows(), 6);
  data.leftCols(4) = mixture.data;
  data.col(4).setConstant(2.5);
  data.col(5) = mixture.data.col(0) + mixture.data.col(1);
  hgp::DpgmmOptions options;
  options.kmax = 8;
  const hgp::DpgmmResult result = fit_or_fail(data, options);
  CHECK(result.kept_columns == std::vector<int>{0, 1, 2, 3, 5});
  CHECK(hgp::adjusted_rand_index(result.labels, mixture.truth) >= 0.95);
  std::printf("[dpgmm] collinear columns: %d clusters, %d covariance repairs\n", result.n_clusters,
              result.covariance_repairs);
}

TEST_CASE("dpgmm: rejects bad input with a reason", "[trainer][dpgmm]") {
  hgp::DpgmmOptions options;
  options.kmax = 5;
  hgp::DpgmmResult result;
  std::string error;
  CHECK_FALSE(hgp::fit_dpgmm(Eigen::MatrixXd::Random(4, 2), options, &result, &error));
  CHECK_THAT(error, Catch::Contains("4 samples"));
  Eigen::MatrixXd with_nan = Eigen::MatrixXd::Random(20, 2);
  with_nan(3, 1) = std::nan("");
  CHECK_FALSE(hgp::fit_dpgmm(with_nan, options, &result, &error));
  CHECK_THAT(error, Catch::Contains("NaN"));
  CHECK_FALSE(hgp::fit_dpgmm(Eigen::MatrixXd::Ones(20, 3), options, &result, &error));
  CHECK_THAT(error, Catch::Contains("constant"));
  options.alpha = 0.0;
  CHECK_FALSE(hgp::fit_dpgmm(Eigen::MatrixXd::Random(20, 2), options, &result, &error));
  CHECK_THAT(error, Catch::Contains("alpha"));
  options.alpha = 0.1;
  options.initial_labels = {0, 1, 2};
  CHECK_FALSE(hgp::fit_dpgmm(Eigen::MatrixXd::Random(20, 2), options, &result, &error));
  CHECK_THAT(error, Catch::Contains("initial_labels"));
}

TEST_CASE("dpgmm: clusters on features when present, on states otherwise", "[trainer][dpgmm]") {
  hgp::TrialSet set;
  set.n_x = 2;
  set.n_u = 1;
  for (int i = 0; i < 2; ++i) {
    hgp::Trial trial;
    trial.id = i;
    trial.X = Eigen::MatrixXd::Constant(3 + i, 2, i);
    trial.U = Eigen::MatrixXd::Zero(3 + i, 1);
    trial.F = Eigen::MatrixXd::Zero(3 + i, 0);
    set.trials.push_back(trial);
  }
  CHECK(hgp::trial_lengths(set) == std::vector<int>{3, 4});
  Eigen::MatrixXd rows = hgp::clustering_input(set);
  CHECK(rows.rows() == 7);
  CHECK(rows.cols() == 2);
  CHECK(rows(5, 1) == 1.0);
  set.n_f = 3;
  for (auto& trial : set.trials) trial.F = Eigen::MatrixXd::Constant(trial.steps(), 3, 7.0 + trial.id);
  rows = hgp::clustering_input(set);
  CHECK(rows.cols() == 3);
  CHECK(rows(0, 2) == 7.0);
  CHECK(rows(6, 0) == 8.0);
}

TEST_CASE("dpgmm oracle: same iterations as sklearn from the same initial labels", "[trainer][dpgmm][oracle]") {
  hgp::DpgmmOptions options;
  options.kmax = 10;
  options.alpha = 0.1;
  check_same_trajectory("trajectory_2d", make_mixture(2, 4, 150, 5.0, 41).data, options, 1);
  options.kmax = 12;
  check_same_trajectory("trajectory_18d", make_mixture(18, 4, 250, 8.0, 43).data, options, 2);
}

TEST_CASE("dpgmm oracle: independent fits agree with sklearn", "[trainer][dpgmm][oracle]") {
  hgp::DpgmmOptions options;
  options.alpha = 0.1;
  options.n_init = 3;
  options.seed = 0;

  SECTION("2-D") {
    const Mixture mixture = make_mixture(2, 4, 150, 8.0, 51);
    options.kmax = 10;
    const hgp::DpgmmResult ours = fit_or_fail(mixture.data, options);
    const OracleOutput sklearn = run_sklearn("independent_2d", mixture.data, options, nullptr);
    const int sklearn_clusters = clusters_with_at_least(sklearn.labels, 1);
    const double ari = hgp::adjusted_rand_index(ours.labels, sklearn.labels);
    std::printf("[oracle] 2-D independent fits: %d clusters (sklearn %d), ARI vs sklearn %.4f\n", ours.n_clusters,
                sklearn_clusters, ari);
    CHECK(ours.n_clusters == sklearn_clusters);
    CHECK(ari >= 0.9);
  }
  SECTION("18-D") {
    // In 18-D both leave a handful of tail points in tiny components, which depend on the
    // k-means draw; the modes are the clusters holding at least 1 % of the data.
    const Mixture mixture = make_mixture(18, 4, 400, 12.0, 53);
    options.kmax = 12;
    const int min_mode = static_cast<int>(mixture.data.rows() / 100);
    const hgp::DpgmmResult ours = fit_or_fail(mixture.data, options);
    const OracleOutput sklearn = run_sklearn("independent_18d", mixture.data, options, nullptr);
    const double ari = hgp::adjusted_rand_index(ours.labels, sklearn.labels);
    std::printf("[oracle] 18-D independent fits: %d modes, %d clusters (sklearn %d modes, %d clusters), "
                "ARI vs sklearn %.4f\n",
                clusters_with_at_least(ours.labels, min_mode), ours.n_clusters,
                clusters_with_at_least(sklearn.labels, min_mode), clusters_with_at_least(sklearn.labels, 1), ari);
    CHECK(clusters_with_at_least(ours.labels, min_mode) == clusters_with_at_least(sklearn.labels, min_mode));
    CHECK(ari >= 0.9);
  }
}

// Not a test: the arm-sized clustering cost (40 trials x 100 steps, 18 features, kmax 20).
TEST_CASE("dpgmm bench: 4000 x 18, kmax 20", "[.bench][dpgmm]") {
  const Mixture mixture = make_mixture(18, 5, 800, 6.0, 61);
  for (const int threads : {1, 2}) {
    hgp::DpgmmOptions options;
    options.kmax = 20;
    options.alpha = 0.1;
    options.n_init = 3;
    options.threads = threads;
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const hgp::DpgmmResult result = fit_or_fail(mixture.data, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    int iterations = 0;
    for (const auto& run : result.runs) iterations += static_cast<int>(run.lower_bound_history.size());
    std::printf("[bench] dpgmm 4000 x 18, kmax 20, n_init 3, threads %d: %.3f s wall, %.3f s CPU (%d iterations, "
                "%.1f ms wall each), %d clusters, ARI %.4f\n",
                threads, seconds, cpu_seconds, iterations, 1e3 * seconds / iterations, result.n_clusters,
                hgp::adjusted_rand_index(result.labels, mixture.truth));
  }
}
