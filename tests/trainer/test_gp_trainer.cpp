// GP hyperparameter training: the optimum against scikit-learn's GaussianProcessRegressor,
// determinism across thread counts, progress reports, failure handling, export through
// the runtime's builder; a hidden [.bench] on arm-sized mode GPs.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data_files.hpp"
#include "gp_export.hpp"
#include "gp_trainer.hpp"

namespace fs = std::filesystem;

namespace {

// A dataset in the trainer's layout: inputs (n_in x n), targets (n x n_out).
struct Data {
  int n_in = 0, n_out = 0, n = 0;
  Eigen::MatrixXd inputs, targets;
  hgp::GpDataset set(const std::string& name = "test") const {
    hgp::GpDataset s;
    s.n_in = n_in;
    s.n_out = n_out;
    s.n = n;
    s.inputs = inputs.data();
    s.targets = targets.data();
    s.name = name;
    return s;
  }
};

// Outputs are smooth functions of the first few inputs in different units, plus noise.
Data make_trainer_data(int n, int n_in, int n_out, double noise_std, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  Data data;
  data.n_in = n_in;
  data.n_out = n_out;
  data.n = n;
  data.inputs.resize(n_in, n);
  data.targets.resize(n, n_out);
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < n_in; ++i) data.inputs(i, a) = (i % 2 ? 5.0 : 0.3) * normal(rng) + i;
    const Eigen::VectorXd x = data.inputs.col(a);
    for (int d = 0; d < n_out; ++d) {
      const double u = (x(d % n_in) - d % n_in) / (d % n_in % 2 ? 5.0 : 0.3);
      const double v = (x((d + 1) % n_in) - (d + 1) % n_in) / ((d + 1) % n_in % 2 ? 5.0 : 0.3);
      data.targets(a, d) = (d + 1) * (std::sin(1.5 * u) + 0.4 * v * v - 0.3 * u * v) + 10 * d +
                           (d + 1) * noise_std * normal(rng);
    }
  }
  return data;
}

fs::path gp_scratch_dir(const std::string& tag) {
  fs::path dir = fs::temp_directory_path() / ("hgp_test_gp_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("GP optimum matches scikit-learn's GaussianProcessRegressor", "[trainer][gp][oracle]") {
  const std::string python = HGP_PYTHON3;
  REQUIRE_FALSE(python.empty());
  const Data data = make_trainer_data(80, 3, 1, 0.1, 2024);
  hgp::GpTrainOptions options;
  options.max_inducing = 0;  // exact
  options.random_starts = 3;
  const hgp::TrainedGp gp = hgp::train_gp(data.set(), options);
  REQUIRE(gp.ok());
  REQUIRE_FALSE(gp.sparse);
  const hgp::TrainedGpOutput& out = gp.outputs[0];

  const fs::path dir = gp_scratch_dir("oracle");
  {
    std::ofstream csv(dir / "data.csv");
    csv << "x0,x1,x2,y\n";
    char line[256];
    for (int a = 0; a < data.n; ++a) {
      std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", data.inputs(0, a),
                    data.inputs(1, a), data.inputs(2, a), data.targets(a, 0));
      csv << line;
    }
    std::ofstream params(dir / "params.csv");
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g,%.17g\n", out.hyper.lengthscale[0],
                  out.hyper.lengthscale[1], out.hyper.lengthscale[2], out.hyper.signal_var,
                  out.hyper.noise_var);
    params << line;
  }
  const std::string command = "'" + python + "' '" + hgp::data_file("tests/trainer/sklearn_gp_oracle.py") + "' '" +
                              (dir / "data.csv").string() + "' '" + (dir / "out.json").string() +
                              "' '" + (dir / "params.csv").string() + "'";
  REQUIRE(std::system(command.c_str()) == 0);
  std::ifstream json_file(dir / "out.json");
  const nlohmann::json oracle = nlohmann::json::parse(json_file);
  fs::remove_all(dir);

  const double sklearn_nlml = -oracle["lml"].get<double>();
  const double sklearn_at_ours = -oracle["lml_at_params"].get<double>();
  std::printf("NLML on 80 points, 3 inputs: hgp %.10g (start %d), sklearn %.10g, "
              "sklearn's NLML at hgp's optimum %.10g\n",
              out.nlml, out.best_start, sklearn_nlml, sklearn_at_ours);
  std::printf("  hgp:     l = [%.4g %.4g %.4g] s_f^2 = %.4g s_n^2 = %.4g\n", out.hyper.lengthscale[0],
              out.hyper.lengthscale[1], out.hyper.lengthscale[2], out.hyper.signal_var,
              out.hyper.noise_var);
  std::printf("  sklearn: l = [%.4g %.4g %.4g] s_f^2 = %.4g s_n^2 = %.4g\n",
              oracle["lengthscale"][0].get<double>(), oracle["lengthscale"][1].get<double>(),
              oracle["lengthscale"][2].get<double>(), oracle["signal_var"].get<double>(),
              oracle["noise_var"].get<double>());
  // Our objective is sklearn's (same data, same centring, natural units)...
  CHECK_THAT(out.nlml, Catch::Matchers::WithinRel(sklearn_at_ours, 1e-9));
  // ...and our optimum is as good as sklearn's or better.
  CHECK(out.nlml <= sklearn_nlml + 1e-3 * std::abs(sklearn_nlml));
}

TEST_CASE("GP training is deterministic and independent of the thread count", "[trainer][gp]") {
  const Data exact_data = make_trainer_data(18, 4, 3, 0.05, 1);
  const Data sparse_data = make_trainer_data(150, 4, 2, 0.05, 2);
  std::vector<hgp::GpDataset> sets = {exact_data.set("exact"), sparse_data.set("sparse")};
  hgp::GpTrainOptions options;
  options.max_inducing = 20;
  options.max_iterations = 40;
  options.random_starts = 1;

  int reports = 0, done = 0;
  options.threads = 1;
  const std::vector<hgp::TrainedGp> one = hgp::train_gps(sets, options, [&](const hgp::GpProgress& p) {
    ++reports;
    if (std::string(p.stage) == "done") ++done;
  });
  options.threads = 2;
  const std::vector<hgp::TrainedGp> two = hgp::train_gps(sets, options);
  CHECK(reports > 10);
  CHECK(done == 5);
  REQUIRE(one.size() == 2);
  CHECK_FALSE(one[0].sparse);
  CHECK(one[1].sparse);
  CHECK(one[1].n_inducing == 20);
  for (int g = 0; g < 2; ++g) {
    REQUIRE(one[g].ok());
    for (int d = 0; d < one[g].n_out; ++d) {
      CHECK(one[g].outputs[d].log_params == two[g].outputs[d].log_params);
      CHECK(one[g].outputs[d].nlml == two[g].outputs[d].nlml);
      CHECK(one[g].outputs[d].start_values.size() == 4);
    }
  }
  CHECK(one[1].outputs[0].inducing.size() == 4 * 20);
}

TEST_CASE("GP trainer reports bad data instead of throwing", "[trainer][gp]") {
  hgp::GpDataset empty;
  empty.n_in = 2;
  empty.n_out = 1;
  empty.n = 0;
  empty.name = "empty";
  const hgp::TrainedGp gp = hgp::train_gp(empty, hgp::GpTrainOptions{});
  CHECK_FALSE(gp.ok());
  REQUIRE(gp.outputs.size() == 1);
  CHECK(gp.outputs[0].message.find("empty") != std::string::npos);

  // One point, a constant output: trains (the box keeps it finite), predicts the constant.
  const Eigen::Vector2d x(1.0, 2.0);
  const double y = 3.0;
  hgp::GpDataset single;
  single.n_in = 2;
  single.n_out = 1;
  single.n = 1;
  single.inputs = x.data();
  single.targets = &y;
  const hgp::TrainedGp one = hgp::train_gp(single, hgp::GpTrainOptions{});
  REQUIRE(one.ok());
  Eigen::MatrixXd mean, var;
  REQUIRE(hgp::predict_gp(single, one, x.data(), 1, &mean, &var, nullptr));
  CHECK_THAT(mean(0, 0), Catch::Matchers::WithinAbs(3.0, 1e-9));
  CHECK(var(0, 0) > 0);
}

TEST_CASE("exported GpSpec predicts what the trainer predicts", "[trainer][gp][export]") {
  const Data exact_data = make_trainer_data(15, 3, 2, 0.05, 5);
  const Data sparse_data = make_trainer_data(120, 3, 2, 0.05, 6);
  hgp::GpTrainOptions options;
  options.max_inducing = 16;
  options.max_iterations = 50;
  options.shared_kernel = GENERATE(false, true);
  INFO("shared kernel " << options.shared_kernel);
  const std::vector<hgp::TrainedGp> gps =
      hgp::train_gps({exact_data.set(), sparse_data.set()}, options);
  const Data queries = make_trainer_data(30, 3, 1, 0, 7);
  for (int g = 0; g < 2; ++g) {
    const Data& data = g == 0 ? exact_data : sparse_data;
    const hgp::TrainedGp& gp = gps[g];
    REQUIRE(gp.ok());
    hgp::GpSpec spec;
    std::string error;
    REQUIRE(hgp::export_gp_spec(data.set(), gp, &spec, &error, options.exact_export_jitter));
    REQUIRE(spec.n_inducing == (g == 0 ? 15 : 16));
    Eigen::MatrixXd mean, var;
    REQUIRE(hgp::predict_gp(data.set(), gp, queries.inputs.data(), queries.n, &mean, &var, &error));

    // The runtime's equations (model_spec.hpp), evaluated here from the spec's arrays.
    const int m = spec.n_inducing, n_in = spec.n_in;
    double worst_mean = 0, worst_var = 0;
    for (int d = 0; d < spec.n_out; ++d) {
      const Eigen::Map<const Eigen::MatrixXd> z(spec.inducing.data() + size_t(d) * n_in * m, n_in, m);
      const Eigen::Map<const Eigen::VectorXd> w(spec.weights.data() + size_t(d) * m, m);
      const Eigen::Map<const Eigen::MatrixXd> l_uu(spec.chol_kuu.data() + size_t(d) * m * m, m, m);
      const Eigen::Map<const Eigen::MatrixXd> l_b(spec.chol_b.data() + size_t(d) * m * m, m, m);
      const Eigen::Map<const Eigen::VectorXd> ell(spec.lengthscale.data() + size_t(d) * n_in, n_in);
      for (int q = 0; q < queries.n; ++q) {
        Eigen::VectorXd k(m);
        for (int j = 0; j < m; ++j)
          k(j) = spec.signal_var[d] *
                 std::exp(-0.5 * ((queries.inputs.col(q) - z.col(j)).array() / ell.array()).square().sum());
        const double mu = spec.output_mean[d] + k.dot(w);
        const Eigen::VectorXd a = l_uu.triangularView<Eigen::Lower>().solve(k);
        const Eigen::VectorXd b = l_b.triangularView<Eigen::Lower>().solve(a);
        const double v = spec.signal_var[d] - a.squaredNorm() + b.squaredNorm() + spec.noise_var[d];
        const double scale = gp.output_scale[d];
        worst_mean = std::max(worst_mean, std::abs(mu - mean(q, d)) / scale);
        worst_var = std::max(worst_var, std::abs(v - var(q, d)) / (scale * scale));
      }
    }
    INFO((g == 0 ? "exact" : "sparse") << ": worst mean error " << worst_mean << ", var error " << worst_var);
    CHECK(worst_mean < 1e-6);
    CHECK(worst_var < 1e-6);
    // A shared kernel is exported as identical arrays in every output (how the runtime
    // recognises it); independent kernels differ.
    bool identical = true;
    for (int d = 1; d < spec.n_out; ++d) {
      identical = identical && std::memcmp(spec.lengthscale.data(), spec.lengthscale.data() + size_t(d) * n_in,
                                           sizeof(double) * n_in) == 0;
      identical = identical && std::memcmp(spec.inducing.data(), spec.inducing.data() + size_t(d) * n_in * m,
                                           sizeof(double) * n_in * m) == 0;
    }
    CHECK(identical == options.shared_kernel);
    CHECK(spec.signal_var[0] != spec.signal_var[1]);
    CHECK(spec.noise_var[0] != spec.noise_var[1]);
  }
}

TEST_CASE("shared-kernel training: one kernel per GP, its own variances per output, any thread count",
          "[trainer][gp][shared]") {
  const Data exact_data = make_trainer_data(18, 4, 3, 0.05, 1);
  const Data sparse_data = make_trainer_data(150, 4, 3, 0.05, 2);
  std::vector<hgp::GpDataset> sets = {exact_data.set("exact"), sparse_data.set("sparse")};
  hgp::GpTrainOptions options;
  options.max_inducing = 20;
  options.max_iterations = 40;
  options.random_starts = 1;
  options.shared_kernel = true;

  int done = 0, whole_gp_reports = 0, other_reports = 0;
  options.threads = 1;
  const std::vector<hgp::TrainedGp> one = hgp::train_gps(sets, options, [&](const hgp::GpProgress& p) {
    if (std::string(p.stage) == "done")
      ++done;
    else
      ++(p.output == -1 ? whole_gp_reports : other_reports);
  });
  options.threads = 2;
  const std::vector<hgp::TrainedGp> two = hgp::train_gps(sets, options);
  CHECK(done == 6);
  CHECK(whole_gp_reports > 10);
  CHECK(other_reports == 0);
  for (int g = 0; g < 2; ++g) {
    INFO(sets[size_t(g)].name);
    REQUIRE(one[g].ok());
    CHECK(one[g].shared_kernel);
    const hgp::TrainedGpOutput& first = one[g].outputs[0];
    for (int d = 0; d < one[g].n_out; ++d) {
      const hgp::TrainedGpOutput& o = one[g].outputs[d];
      CHECK(o.log_params == two[g].outputs[d].log_params);
      CHECK(o.nlml == two[g].outputs[d].nlml);
      CHECK(o.hyper.lengthscale == first.hyper.lengthscale);
      CHECK(o.inducing == first.inducing);
      CHECK(o.start_values == first.start_values);
      CHECK(o.start_values.size() == 4);
      CHECK(std::isfinite(o.nlml));
    }
    // Each output keeps its own signal and noise variance, in its own standardised units.
    const int signal = hgp::log_signal_index(4), noise = hgp::log_noise_index(4);
    for (int d = 1; d < one[g].n_out; ++d) {
      CHECK(one[g].outputs[d].log_params[signal] != first.log_params[signal]);
      CHECK(one[g].outputs[d].log_params[noise] != first.log_params[noise]);
    }
  }
  CHECK(one[1].outputs[2].inducing.size() == 4 * 20);
}

TEST_CASE("a shared kernel finds the input no output depends on", "[trainer][gp][shared]") {
  // Output 0 depends on input 0, output 1 on input 1, neither on input 2.
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal(0, 1);
  Data data;
  data.n_in = 3;
  data.n_out = 2;
  data.n = 60;
  data.inputs.resize(3, data.n);
  data.targets.resize(data.n, 2);
  for (int a = 0; a < data.n; ++a) {
    for (int i = 0; i < 3; ++i) data.inputs(i, a) = normal(rng);
    data.targets(a, 0) = std::sin(1.5 * data.inputs(0, a)) + 0.05 * normal(rng);
    data.targets(a, 1) = 4 * std::cos(data.inputs(1, a)) + 0.2 * normal(rng);
  }
  hgp::GpTrainOptions options;
  options.max_inducing = 0;
  options.shared_kernel = true;
  const hgp::TrainedGp gp = hgp::train_gp(data.set(), options);
  REQUIRE(gp.ok());
  const std::vector<double>& l = gp.outputs[0].hyper.lengthscale;
  INFO("lengthscales " << l[0] << " " << l[1] << " " << l[2]);
  CHECK(l[2] > 10 * std::max(l[0], l[1]));
}

TEST_CASE("a shared kernel of a single output trains as the output alone", "[trainer][gp][shared]") {
  const Data exact_data = make_trainer_data(20, 3, 1, 0.05, 12);
  const Data sparse_data = make_trainer_data(100, 3, 1, 0.05, 13);
  hgp::GpTrainOptions options;
  options.max_inducing = 16;
  options.max_iterations = 40;
  const std::vector<hgp::TrainedGp> alone = hgp::train_gps({exact_data.set(), sparse_data.set()}, options);
  options.shared_kernel = true;
  const std::vector<hgp::TrainedGp> shared = hgp::train_gps({exact_data.set(), sparse_data.set()}, options);
  for (int g = 0; g < 2; ++g) {
    REQUIRE(alone[g].ok());
    REQUIRE(shared[g].ok());
    CHECK(alone[g].outputs[0].log_params == shared[g].outputs[0].log_params);
    CHECK(alone[g].outputs[0].nlml == shared[g].outputs[0].nlml);
  }
}

// Timing of arm-sized mode GPs: 600 points, 21 inputs (14 state + 7 action), 14 outputs,
// sparse (the arm's modes are above M); the exact GP on 2 of the outputs for reference.
TEST_CASE("bench: arm-sized mode GP training", "[.bench][trainer][gp]") {
  const Data data = make_trainer_data(600, 21, 14, 0.05, 99);
  for (int max_inducing : {64, 0}) {
    Data subset = data;
    if (max_inducing == 0) {
      subset.n_out = 2;
      subset.targets = data.targets.leftCols(2);
    }
    hgp::GpTrainOptions options;
    options.max_inducing = max_inducing;
    options.threads = 2;
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const hgp::TrainedGp gp = hgp::train_gp(subset.set(), options);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int evaluations = 0, iterations = 0;
    double nlml = 0;
    for (const hgp::TrainedGpOutput& o : gp.outputs)
      evaluations += o.evaluations, iterations += o.iterations, nlml += o.nlml;
    const int n_out = subset.n_out;
    std::printf("%s (n=600, D=21, %d outputs, 2 threads): wall %.2f s, cpu %.2f s (%.3f s/output), "
                "%.1f evaluations/output, %.1f iterations/output, %.2f ms cpu/evaluation, "
                "mean NLML/n %.4f (first 2 outputs %.4f), ok=%d\n",
                max_inducing ? "VFE M=64" : "exact", n_out, wall, cpu, cpu / n_out,
                double(evaluations) / n_out, double(iterations) / n_out, 1e3 * cpu / evaluations,
                nlml / n_out / 600, (gp.outputs[0].nlml + gp.outputs[1].nlml) / 2 / 600, gp.ok());
  }
}
