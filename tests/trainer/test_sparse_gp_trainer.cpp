// Sparse GP (VFE): gradient w.r.t. hyperparameters and inducing inputs, the bound
// property, k-means initialisation, and held-out quality against the exact GP.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "gp_marginal_likelihood.hpp"
#include "gp_trainer.hpp"
#include "gradient_check.hpp"
#include "sparse_gp_trainer.hpp"

namespace {

double test_function(const Eigen::VectorXd& x) {
  return std::sin(2 * x(0)) + 0.5 * std::cos(x(1)) * x(0) + 0.2 * x.squaredNorm();
}

void make_sparse_data(int n, int d, double noise_std, uint64_t seed, Eigen::MatrixXd* x,
               Eigen::VectorXd* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  x->resize(n, d);
  y->resize(n);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < d; ++i) (*x)(a, i) = normal(rng);
    (*y)(a) = test_function(x->row(a).transpose()) + noise_std * normal(rng);
  }
}

}  // namespace

TEST_CASE("VFE gradient matches central differences (hyperparameters and inducing inputs)",
          "[trainer][sparse]") {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  make_sparse_data(60, 3, 0.1, 5, &x, &y);
  y.array() -= y.mean();
  const int m = 8;
  const Eigen::MatrixXd z = hgp::kmeans_inducing(x, m, 9);
  std::mt19937_64 rng(21);
  std::normal_distribution<double> normal(0, 0.4);
  double worst_fixed = 0, worst_joint = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd hyper(5);
    for (int i = 0; i < 3; ++i) hyper(i) = std::log(1.2) + normal(rng);
    hyper(3) = normal(rng);
    hyper(4) = std::log(0.05) + normal(rng);
    hgp::VfeBound fixed(x, y, z, false);
    worst_fixed = std::max(worst_fixed, hgp_test::gradient_check(fixed, hyper, 1e-5));

    hgp::VfeBound joint(x, y, z, true);
    Eigen::VectorXd params(5 + 3 * m);
    params.head(5) = hyper;
    for (int k = 0; k < 3 * m; ++k) params(5 + k) = z(k % 3, k / 3) + 0.2 * normal(rng);
    worst_joint = std::max(worst_joint, hgp_test::gradient_check(joint, params, 1e-5));
  }
  INFO("worst relative error: fixed Z " << worst_fixed << ", joint " << worst_joint);
  std::printf("VFE gradient check: worst relative error %.2e (hyperparameters), %.2e (joint)\n",
              worst_fixed, worst_joint);
  CHECK(worst_fixed < 1e-6);
  CHECK(worst_joint < 1e-6);
}

TEST_CASE("VFE is an upper bound on the exact NLML, tight with Z = X", "[trainer][sparse]") {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  make_sparse_data(50, 2, 0.1, 8, &x, &y);
  y.array() -= y.mean();
  Eigen::VectorXd hyper(4);
  hyper << std::log(0.9), std::log(1.4), std::log(1.1), std::log(0.02);
  hgp::ExactGpNlml exact(x, y);
  double exact_value = 0;
  REQUIRE(exact.Evaluate(hyper.data(), &exact_value, nullptr));
  for (int m : {5, 10, 20}) {
    hgp::VfeBound vfe(x, y, hgp::kmeans_inducing(x, m, 1), false);
    double bound = 0;
    REQUIRE(vfe.Evaluate(hyper.data(), &bound, nullptr));
    CHECK(bound >= exact_value - 1e-9);
  }
  hgp::VfeBound full(x, y, x.transpose(), false, 1e-10);
  double bound = 0;
  REQUIRE(full.Evaluate(hyper.data(), &bound, nullptr));
  CHECK_THAT(bound, Catch::Matchers::WithinAbs(exact_value, 1e-4));
}

TEST_CASE("k-means inducing inputs are deterministic and spread over the data",
          "[trainer][sparse]") {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  make_sparse_data(300, 2, 0.1, 4, &x, &y);
  const Eigen::MatrixXd a = hgp::kmeans_inducing(x, 16, 77);
  const Eigen::MatrixXd b = hgp::kmeans_inducing(x, 16, 77);
  CHECK(a == b);
  REQUIRE(a.rows() == 2);
  REQUIRE(a.cols() == 16);
  // Every centre is distinct, and every point is near some centre.
  for (int i = 0; i < 16; ++i)
    for (int j = i + 1; j < 16; ++j) CHECK((a.col(i) - a.col(j)).norm() > 1e-6);
  double worst = 0;
  for (int p = 0; p < 300; ++p)
    worst = std::max(worst, (a.colwise() - x.row(p).transpose()).colwise().norm().minCoeff());
  CHECK(worst < 1.5);
  CHECK(hgp::kmeans_inducing(x.topRows(10), 16, 1).cols() == 10);  // n <= m: the inputs
}

TEST_CASE("sparse GP (VFE, M = 40) is close to the exact GP on held-out data",
          "[trainer][sparse]") {
  const int n_train = 500, n_test = 400, d = 3;
  Eigen::MatrixXd x_train, x_test;
  Eigen::VectorXd y_train, y_test;
  make_sparse_data(n_train, d, 0.1, 31, &x_train, &y_train);
  make_sparse_data(n_test, d, 0.1, 32, &x_test, &y_test);
  const Eigen::MatrixXd inputs = x_train.transpose();  // (d x n), the dataset layout
  const Eigen::MatrixXd queries = x_test.transpose();
  hgp::GpDataset set;
  set.n_in = d;
  set.n_out = 1;
  set.n = n_train;
  set.inputs = inputs.data();
  set.targets = y_train.data();
  set.name = "held-out";

  auto evaluate = [&](int max_inducing, double* nll, double* rmse, double* seconds) {
    hgp::GpTrainOptions options;
    options.max_inducing = max_inducing;
    options.seed = 3;
    const hgp::TrainedGp gp = hgp::train_gp(set, options);
    REQUIRE(gp.ok());
    CHECK(gp.sparse == (max_inducing > 0));
    Eigen::MatrixXd mean, var;
    std::string error;
    REQUIRE(hgp::predict_gp(set, gp, queries.data(), n_test, &mean, &var, &error));
    const Eigen::ArrayXd r = mean.col(0) - y_test;
    *nll = (0.5 * std::log(2 * M_PI) + 0.5 * var.col(0).array().log() +
            0.5 * r.square() / var.col(0).array()).mean();
    *rmse = std::sqrt(r.square().mean());
    *seconds = gp.seconds;
  };
  double nll_exact = 0, rmse_exact = 0, t_exact = 0, nll_sparse = 0, rmse_sparse = 0, t_sparse = 0;
  evaluate(0, &nll_exact, &rmse_exact, &t_exact);
  evaluate(40, &nll_sparse, &rmse_sparse, &t_sparse);
  std::printf("held-out (n=%d train, %d test, D=%d, noise std 0.1): exact NLL %.4f RMSE %.4f "
              "(%.2f s); VFE M=40 NLL %.4f RMSE %.4f (%.2f s)\n",
              n_train, n_test, d, nll_exact, rmse_exact, t_exact, nll_sparse, rmse_sparse, t_sparse);
  // Noise std 0.1 => the best possible NLL is ~ -0.88 and RMSE ~ 0.1.
  CHECK(rmse_exact < 0.16);
  CHECK(nll_sparse < nll_exact + 0.15);
  CHECK(rmse_sparse < 1.2 * rmse_exact);
}
