// SharedVfeBound against the sum of independent VfeBounds on the same shared parameters
// (values per output, gradients), and its gradient against central differences.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "gradient_check.hpp"
#include "shared_kernel_objective.hpp"
#include "shared_vfe_bound.hpp"
#include "sparse_gp_trainer.hpp"

namespace {

constexpr int kInputs = 4, kOutputs = 3, kInducing = 7;

struct Problem {
  Eigen::MatrixXd x, y, z;  // (n x D), (n x K) centred, (D x m)
};

Problem make_problem(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  Problem p;
  p.x.resize(n, kInputs);
  p.y.resize(n, kOutputs);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < kInputs; ++i) p.x(a, i) = normal(rng);
    for (int k = 0; k < kOutputs; ++k)
      p.y(a, k) = (k + 1) * std::sin((k + 1) * p.x(a, k)) + p.x(a, 3) * p.x(a, 0) + 0.1 * (k + 1) * normal(rng);
  }
  p.y.rowwise() -= p.y.colwise().mean();
  p.z = hgp::kmeans_inducing(p.x, kInducing, seed + 1);
  return p;
}

hgp::SharedKernelSum independent_sum(const Problem& p, bool train_inducing, double jitter) {
  std::vector<std::unique_ptr<hgp::GpObjective>> outputs;
  for (int k = 0; k < kOutputs; ++k)
    outputs.push_back(std::make_unique<hgp::VfeBound>(p.x, p.y.col(k), p.z, train_inducing, jitter));
  return hgp::SharedKernelSum(kInputs, std::move(outputs));
}

Eigen::VectorXd random_bound_params(const hgp::SharedKernelObjective& objective, const Problem& p, std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0, 0.5);
  Eigen::VectorXd params(objective.NumParameters());
  for (int i = 0; i < kInputs; ++i) params(i) = std::log(1.5) + normal(*rng);
  for (int k = 0; k < kOutputs; ++k) {
    params(kInputs + 2 * k) = std::log(k + 1.0) + normal(*rng);
    params(kInputs + 2 * k + 1) = std::log(0.03) + normal(*rng);
  }
  const int tail = objective.NumParameters() - (kInputs + 2 * kOutputs);
  for (int j = 0; j < tail; ++j) params(params.size() - tail + j) = p.z(j % kInputs, j / kInputs) + 0.3 * normal(*rng);
  return params;
}

}  // namespace

TEST_CASE("SharedVfeBound equals the sum of the outputs' VfeBounds, value and gradient", "[trainer][shared][sparse]") {
  const Problem p = make_problem(80, 3);
  std::mt19937_64 rng(5);
  // 1e-4: a jitter large enough for its share of the signal gradient to show.
  for (double jitter : {1e-6, 1e-4}) {
    for (bool train_inducing : {false, true}) {
      INFO("jitter " << jitter << ", train inducing " << train_inducing);
      hgp::SharedVfeBound shared(p.x, p.y, p.z, train_inducing, jitter);
      hgp::SharedKernelSum sum = independent_sum(p, train_inducing, jitter);
      REQUIRE(shared.NumParameters() == sum.NumParameters());
      for (int trial = 0; trial < 3; ++trial) {
        const Eigen::VectorXd params = random_bound_params(shared, p, &rng);
        Eigen::VectorXd g_shared(params.size()), g_sum(params.size());
        double v_shared = 0, v_sum = 0;
        REQUIRE(shared.Evaluate(params.data(), &v_shared, g_shared.data()));
        REQUIRE(sum.Evaluate(params.data(), &v_sum, g_sum.data()));
        CHECK(shared.output_jitter(0) == sum.output_jitter(0));
        for (int k = 0; k < kOutputs; ++k)
          CHECK_THAT(shared.output_value(k), Catch::Matchers::WithinRel(sum.output_value(k), 1e-10));
        CHECK_THAT(v_shared, Catch::Matchers::WithinRel(v_sum, 1e-10));
        const double scale = std::max(1.0, g_sum.cwiseAbs().maxCoeff());
        INFO("gradients: shared " << g_shared.transpose() << "\n  sum " << g_sum.transpose());
        CHECK((g_shared - g_sum).cwiseAbs().maxCoeff() / scale < 1e-9);
      }
    }
  }
}

TEST_CASE("SharedVfeBound gradient matches central differences", "[trainer][shared][sparse]") {
  const Problem p = make_problem(60, 11);
  std::mt19937_64 rng(13);
  for (bool train_inducing : {false, true}) {
    hgp::SharedVfeBound shared(p.x, p.y, p.z, train_inducing);
    double worst = 0;
    for (int trial = 0; trial < 3; ++trial)
      worst = std::max(worst, hgp_test::gradient_check(shared, random_bound_params(shared, p, &rng), 1e-5));
    INFO("train inducing " << train_inducing << ": worst relative gradient error " << worst);
    CHECK(worst < 1e-6);
  }
}
