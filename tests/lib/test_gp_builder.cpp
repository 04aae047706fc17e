// Tests of build_gp_spec: with the training inputs as inducing points the sparse
// runtime equations equal an exact GP computed here independently (dense Eigen,
// (K + noise I) solve); with fewer inducing points they equal the textbook FITC and
// VFE predictive equations, also computed densely here.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <random>

#include "gp_predict.hpp"
#include "gp_builder.hpp"
#include "test_support.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Problem {
  int n_in = 3, n_out = 2, n = 40;
  MatrixXd x;  // (n_in x n)
  MatrixXd y;  // (n x n_out)
  hgp::GpBuildInput input;
};

Problem random_problem(uint64_t seed, int n = 40) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Problem p;
  p.n = n;
  p.x = MatrixXd(p.n_in, p.n);
  for (int j = 0; j < p.n; ++j)
    for (int i = 0; i < p.n_in; ++i) p.x(i, j) = 4 * u(rng) - 2;
  p.y = MatrixXd(p.n, p.n_out);
  for (int j = 0; j < p.n; ++j) {
    p.y(j, 0) = std::sin(p.x(0, j)) + 0.5 * p.x(1, j) * p.x(2, j) + 0.05 * (u(rng) - 0.5);
    p.y(j, 1) = std::cos(p.x(1, j) + p.x(2, j)) + 0.05 * (u(rng) - 0.5);
  }
  p.input.n_in = p.n_in;
  p.input.n_out = p.n_out;
  p.input.n_train = p.n;
  p.input.inputs = p.x.data();
  p.input.targets = p.y.data();
  p.input.output_mean = {0.3, -0.2};
  for (int d = 0; d < p.n_out; ++d) {
    hgp::GpHyper h;
    for (int i = 0; i < p.n_in; ++i) h.lengthscale.push_back(0.8 + 0.6 * u(rng));
    h.signal_var = 0.5 + u(rng);
    h.noise_var = 1e-2 * (1 + u(rng));
    p.input.hyper.push_back(h);
  }
  return p;
}

MatrixXd se(const MatrixXd& a, const MatrixXd& b, const hgp::GpHyper& h) {
  MatrixXd k(a.cols(), b.cols());
  for (int i = 0; i < a.cols(); ++i)
    for (int j = 0; j < b.cols(); ++j) {
      double s = 0;
      for (int r = 0; r < a.rows(); ++r) {
        const double t = (a(r, i) - b(r, j)) / h.lengthscale[r];
        s += t * t;
      }
      k(i, j) = h.signal_var * std::exp(-0.5 * s);
    }
  return k;
}

MatrixXd random_queries(int n_in, int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  MatrixXd q(n_in, count);
  for (int j = 0; j < count; ++j)
    for (int i = 0; i < n_in; ++i) q(i, j) = u(rng);
  return q;
}

struct Prediction {
  MatrixXd mean, latent_var, noisy_var;  // (n_out x points)
};

Prediction runtime_predict(const hgp::GpSpec& spec, const MatrixXd& queries) {
  const hgp::GpView view = hgp_test::gp_view(spec);
  const int points = int(queries.cols());
  hgp_test::AlignedBuffer memory(hgp::gp_predict_scratch_bytes(spec.n_in, spec.n_inducing, points));
  hgp::ScratchArena scratch(memory.data, memory.size);
  Prediction p;
  p.mean.resize(spec.n_out, points);
  p.latent_var.resize(spec.n_out, points);
  p.noisy_var.resize(spec.n_out, points);
  MatrixXd mean2(spec.n_out, points);
  REQUIRE(hgp::gp_predict(view, queries.data(), points, false, p.mean.data(), p.latent_var.data(), scratch));
  REQUIRE(hgp::gp_predict(view, queries.data(), points, true, mean2.data(), p.noisy_var.data(), scratch));
  CHECK(mean2 == p.mean);
  return p;
}

void check_close(double value, double expected, double relative) {
  CHECK_THAT(value, Catch::Matchers::WithinRel(expected, relative) ||
                        Catch::Matchers::WithinAbs(expected, 1e-14));
}

}  // namespace

TEST_CASE("exact GP as the sparse case with Z = X equals a dense exact GP", "[lib][gp][builder]") {
  for (auto method : {hgp::SparseMethod::kFitc, hgp::SparseMethod::kVfe}) {
    for (uint64_t seed : {1u, 2u, 3u}) {
      Problem p = random_problem(seed);
      p.input.method = method;
      hgp::GpSpec spec;
      std::string error;
      REQUIRE(hgp::build_gp_spec(p.input, &spec, &error));
      REQUIRE(spec.n_inducing == p.n);
      const MatrixXd q = random_queries(p.n_in, 50, seed + 100);
      const Prediction got = runtime_predict(spec, q);
      for (int d = 0; d < p.n_out; ++d) {
        const hgp::GpHyper& h = p.input.hyper[d];
        MatrixXd k_noisy = se(p.x, p.x, h);
        k_noisy.diagonal().array() += h.noise_var;
        const Eigen::LLT<MatrixXd> llt(k_noisy);
        const VectorXd alpha = llt.solve((p.y.col(d).array() - p.input.output_mean[d]).matrix());
        const MatrixXd k_star = se(p.x, q, h);  // (n x points)
        const MatrixXd v = llt.matrixL().solve(k_star);
        for (int j = 0; j < q.cols(); ++j) {
          const double mean = p.input.output_mean[d] + k_star.col(j).dot(alpha);
          const double latent = h.signal_var - v.col(j).squaredNorm();
          check_close(got.mean(d, j), mean, 1e-9);
          check_close(got.noisy_var(d, j), latent + h.noise_var, 1e-9);
          CHECK_THAT(got.latent_var(d, j), Catch::Matchers::WithinAbs(latent, 1e-9 * h.signal_var));
        }
      }
    }
  }
}

TEST_CASE("sparse FITC and VFE equal the textbook predictive equations", "[lib][gp][builder]") {
  for (auto method : {hgp::SparseMethod::kFitc, hgp::SparseMethod::kVfe}) {
    Problem p = random_problem(7, 60);
    const int m = 15;
    p.input.method = method;
    p.input.n_inducing = m;
    const MatrixXd z = random_queries(p.n_in, m, 99) * 0.8;
    for (int d = 0; d < p.n_out; ++d)
      p.input.inducing.emplace_back(z.data(), z.data() + z.size());
    hgp::GpSpec spec;
    std::string error;
    REQUIRE(hgp::build_gp_spec(p.input, &spec, &error));
    const MatrixXd q = random_queries(p.n_in, 30, 5);
    const Prediction got = runtime_predict(spec, q);
    for (int d = 0; d < p.n_out; ++d) {
      const hgp::GpHyper& h = p.input.hyper[d];
      MatrixXd kuu = se(z, z, h);
      kuu.diagonal().array() += p.input.jitter * h.signal_var;
      const MatrixXd kuf = se(z, p.x, h);
      const MatrixXd kuu_inv = kuu.inverse();
      VectorXd lambda = VectorXd::Constant(p.n, h.noise_var);
      if (method == hgp::SparseMethod::kFitc)
        for (int i = 0; i < p.n; ++i)
          lambda[i] += h.signal_var - kuf.col(i).dot(kuu_inv * kuf.col(i));
      const MatrixXd sigma =
          (kuu + kuf * lambda.cwiseInverse().asDiagonal() * kuf.transpose()).inverse();
      const VectorXd r = p.y.col(d).array() - p.input.output_mean[d];
      const VectorXd w = sigma * kuf * lambda.cwiseInverse().asDiagonal() * r;
      const MatrixXd ks = se(z, q, h);
      for (int j = 0; j < q.cols(); ++j) {
        const VectorXd k = ks.col(j);
        const double mean = p.input.output_mean[d] + k.dot(w);
        const double var = h.signal_var - k.dot(kuu_inv * k) + k.dot(sigma * k) + h.noise_var;
        check_close(got.mean(d, j), mean, 1e-8);
        check_close(got.noisy_var(d, j), var, 1e-8);
      }
    }
  }
}

TEST_CASE("gp builder rejects bad hyperparameters with a reason", "[lib][gp][builder]") {
  Problem p = random_problem(3);
  p.input.hyper[1].noise_var = 0;
  hgp::GpSpec spec;
  std::string error;
  CHECK_FALSE(hgp::build_gp_spec(p.input, &spec, &error));
  CHECK(error.find("positive") != std::string::npos);
  p = random_problem(3);
  p.input.hyper[0].lengthscale.pop_back();
  CHECK_FALSE(hgp::build_gp_spec(p.input, &spec, &error));
}
