// The shared-kernel objective: its value is the outputs' objectives summed at their own
// parameters, its gradient matches central differences (exact, VFE with fixed and with
// trained inducing inputs), and with one output it is that output's objective unchanged.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "gp_marginal_likelihood.hpp"
#include "gradient_check.hpp"
#include "shared_kernel_objective.hpp"
#include "sparse_gp_trainer.hpp"

namespace {

constexpr int kObjectiveInputs = 3, kObjectiveOutputs = 3;

// Inputs (n x 3) and centred targets (n x 3): smooth functions of different inputs at
// different scales, so each output has its own optimum.
void make_objective_data(int n, uint64_t seed, Eigen::MatrixXd* x, Eigen::MatrixXd* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  x->resize(n, kObjectiveInputs);
  y->resize(n, kObjectiveOutputs);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < kObjectiveInputs; ++i) (*x)(a, i) = normal(rng);
    (*y)(a, 0) = std::sin(2 * (*x)(a, 0)) + 0.1 * normal(rng);
    (*y)(a, 1) = 3 * std::cos((*x)(a, 1)) * (*x)(a, 0) + 0.3 * normal(rng);
    (*y)(a, 2) = 0.2 * (*x).row(a).squaredNorm() + 0.02 * normal(rng);
  }
  y->rowwise() -= y->colwise().mean();
}

enum class Kind { kExact, kVfeFixed, kVfeJoint };

std::unique_ptr<hgp::GpObjective> make_output(Kind kind, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                                              const Eigen::MatrixXd& z) {
  if (kind == Kind::kExact) return std::make_unique<hgp::ExactGpNlml>(x, y);
  return std::make_unique<hgp::VfeBound>(x, y, z, kind == Kind::kVfeJoint);
}

hgp::SharedKernelSum make_shared(Kind kind, const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
                                       const Eigen::MatrixXd& z, int n_outputs) {
  std::vector<std::unique_ptr<hgp::GpObjective>> outputs;
  for (int k = 0; k < n_outputs; ++k) outputs.push_back(make_output(kind, x, y.col(k), z));
  return hgp::SharedKernelSum(kObjectiveInputs, std::move(outputs));
}

// Shared lengthscales, a different signal and noise variance per output, and (joint VFE)
// inducing inputs moved off the k-means centres.
Eigen::VectorXd random_objective_params(const hgp::SharedKernelObjective& objective, const Eigen::MatrixXd& z,
                              std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0, 0.4);
  Eigen::VectorXd p(objective.NumParameters());
  for (int i = 0; i < kObjectiveInputs; ++i) p(i) = std::log(1.2) + normal(*rng);
  for (int k = 0; k < objective.num_outputs(); ++k) {
    p(kObjectiveInputs + 2 * k) = normal(*rng);
    p(kObjectiveInputs + 2 * k + 1) = std::log(0.05) + normal(*rng);
  }
  const int tail = objective.NumParameters() - (kObjectiveInputs + 2 * objective.num_outputs());
  for (int j = 0; j < tail; ++j) p(p.size() - tail + j) = z(j % kObjectiveInputs, j / kObjectiveInputs) + 0.2 * normal(*rng);
  return p;
}

}  // namespace

TEST_CASE("shared-kernel value is the sum of the outputs' objectives at their own parameters",
          "[trainer][shared]") {
  Eigen::MatrixXd x, y;
  make_objective_data(40, 3, &x, &y);
  const Eigen::MatrixXd z = hgp::kmeans_inducing(x, 6, 4);
  std::mt19937_64 rng(8);
  for (Kind kind : {Kind::kExact, Kind::kVfeFixed, Kind::kVfeJoint}) {
    hgp::SharedKernelSum shared = make_shared(kind, x, y, z, kObjectiveOutputs);
    const int tail = kind == Kind::kVfeJoint ? kObjectiveInputs * 6 : 0;
    REQUIRE(shared.NumParameters() == kObjectiveInputs + 2 * kObjectiveOutputs + tail);
    const Eigen::VectorXd p = random_objective_params(shared, z, &rng);
    double total = 0;
    REQUIRE(shared.Evaluate(p.data(), &total, nullptr));
    double sum = 0;
    for (int k = 0; k < kObjectiveOutputs; ++k) {
      // Output k on its own, with its parameters laid out by hand.
      Eigen::VectorXd own(kObjectiveInputs + 2 + tail);
      own << p.head(kObjectiveInputs), p(kObjectiveInputs + 2 * k), p(kObjectiveInputs + 2 * k + 1), p.tail(tail);
      CHECK(shared.output_params(p.data(), k) == own);
      const std::unique_ptr<hgp::GpObjective> alone = make_output(kind, x, y.col(k), z);
      double value = 0;
      REQUIRE(alone->Evaluate(own.data(), &value, nullptr));
      CHECK(shared.output_value(k) == value);
      sum += value;
    }
    CHECK(total == Approx(sum).epsilon(1e-14));
  }
}

TEST_CASE("shared-kernel gradient matches central differences", "[trainer][shared]") {
  Eigen::MatrixXd x, y;
  make_objective_data(50, 5, &x, &y);
  const Eigen::MatrixXd z = hgp::kmeans_inducing(x, 8, 9);
  std::mt19937_64 rng(21);
  for (Kind kind : {Kind::kExact, Kind::kVfeFixed, Kind::kVfeJoint}) {
    hgp::SharedKernelSum shared = make_shared(kind, x, y, z, kObjectiveOutputs);
    double worst = 0;
    for (int trial = 0; trial < 3; ++trial)
      worst = std::max(worst, hgp_test::gradient_check(shared, random_objective_params(shared, z, &rng), 1e-5));
    INFO("objective " << int(kind) << ": worst relative gradient error " << worst);
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("a shared kernel of one output is that output's objective, bit for bit", "[trainer][shared]") {
  Eigen::MatrixXd x, y;
  make_objective_data(30, 6, &x, &y);
  const Eigen::MatrixXd z = hgp::kmeans_inducing(x, 5, 2);
  std::mt19937_64 rng(3);
  for (Kind kind : {Kind::kExact, Kind::kVfeJoint}) {
    hgp::SharedKernelSum shared = make_shared(kind, x, y, z, 1);
    const std::unique_ptr<hgp::GpObjective> alone = make_output(kind, x, y.col(0), z);
    REQUIRE(shared.NumParameters() == alone->NumParameters());
    const Eigen::VectorXd p = random_objective_params(shared, z, &rng);
    Eigen::VectorXd g_shared(p.size()), g_alone(p.size());
    double v_shared = 0, v_alone = 0;
    REQUIRE(shared.Evaluate(p.data(), &v_shared, g_shared.data()));
    REQUIRE(alone->Evaluate(p.data(), &v_alone, g_alone.data()));
    CHECK(v_shared == v_alone);
    CHECK(g_shared == g_alone);
  }
}

TEST_CASE("a broadcast start gives every output the start's variances", "[trainer][shared]") {
  Eigen::VectorXd start(kObjectiveInputs + 2);
  start << 0.1, 0.2, 0.3, -1.0, -2.0;
  const Eigen::VectorXd p = hgp::broadcast_hyper_start(start, kObjectiveInputs, 2);
  Eigen::VectorXd expected(kObjectiveInputs + 4);
  expected << 0.1, 0.2, 0.3, -1.0, -2.0, -1.0, -2.0;
  CHECK(p == expected);
  CHECK(hgp::broadcast_hyper_start(start, kObjectiveInputs, 1) == start);
}
