// baseline_uann.cpp - PETS: bootstrap ensemble of probabilistic MLPs, TS-infinity or averaged
// particle propagation.
#include "baseline_uann.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>

#include "parallel_for.hpp"
#include "elapsed_time.hpp"

namespace hgp {
namespace {

// log(1 + exp(z)) without overflow, and its derivative, the logistic function.
Eigen::ArrayXXd softplus(const Eigen::ArrayXXd& z) { return z.max(0.0) + (-z.abs()).exp().log1p(); }
Eigen::ArrayXXd logistic(const Eigen::ArrayXXd& z) { return 1.0 / (1.0 + (-z).exp()); }

// The bounded log-variance and the two logistic factors its gradient needs.
struct BoundedLogvar {
  Eigen::ArrayXXd lv;     // min + softplus(b)
  Eigen::ArrayXXd sig_a;  // logistic(max - raw)
  Eigen::ArrayXXd sig_b;  // logistic(lv1 - min), lv1 = max - softplus(max - raw)
};
BoundedLogvar bound_logvar(const Eigen::ArrayXXd& raw, const Eigen::ArrayXd& max_lv,
                           const Eigen::ArrayXd& min_lv) {
  BoundedLogvar out;
  const Eigen::ArrayXXd a = (-raw).colwise() + max_lv;
  const Eigen::ArrayXXd lv1 = (-softplus(a)).colwise() + max_lv;
  const Eigen::ArrayXXd b = lv1.colwise() - min_lv;
  out.lv = softplus(b).colwise() + min_lv;
  out.sig_a = logistic(a);
  out.sig_b = logistic(b);
  return out;
}

}  // namespace

const char* propagation_name(Propagation p) { return p == Propagation::kTsInf ? "ts-inf" : "average"; }

bool parse_propagation(const std::string& name, Propagation* p) {
  if (name == "ts-inf") *p = Propagation::kTsInf;
  else if (name == "average") *p = Propagation::kAverage;
  else return false;
  return true;
}

void ProbabilisticNet::predict(const double* params, const Eigen::MatrixXd& x, Eigen::MatrixXd* mean,
                               Eigen::MatrixXd* logvar) const {
  const Eigen::MatrixXd out = mlp.predict(params, x);
  const Eigen::Map<const Eigen::ArrayXd> max_lv(params + max_logvar_offset(), n_y);
  const Eigen::Map<const Eigen::ArrayXd> min_lv(params + min_logvar_offset(), n_y);
  *mean = out.topRows(n_y);
  *logvar = bound_logvar(out.bottomRows(n_y).array(), max_lv, min_lv).lv.matrix();
}

ProbabilisticNet make_probabilistic_net(int n_in, int n_y, const std::vector<int>& hidden) {
  MlpShape shape;
  shape.n_in = n_in;
  shape.hidden = hidden;
  shape.n_out = 2 * n_y;
  shape.hidden_activation = Activation::kSwish;
  ProbabilisticNet net;
  net.mlp = Mlp(shape);
  net.n_y = n_y;
  return net;
}

void initialize_probabilistic_net(const ProbabilisticNet& net, std::mt19937_64* rng, double* params) {
  net.mlp.initialize(rng, params);
  for (int d = 0; d < net.n_y; ++d) {
    params[net.max_logvar_offset() + d] = 0.5;
    params[net.min_logvar_offset() + d] = -10.0;
  }
}

std::vector<double> pets_weight_decays(int layers) {
  std::vector<double> decay(layers, 7.5e-5);
  const double first[] = {2.5e-5, 5e-5, 7.5e-5};
  for (int l = 0; l + 1 < layers && l < 3; ++l) decay[l] = first[l];
  decay[layers - 1] = 1e-4;
  return decay;
}

double probabilistic_loss(const ProbabilisticNet& net, const double* params, const Eigen::MatrixXd& x,
                          const Eigen::MatrixXd& y, const std::vector<double>& weight_decay,
                          double bound_weight, double* gradient) {
  const int n_y = net.n_y;
  const double c = 1.0 / (double(x.cols()) * n_y);
  const Eigen::Map<const Eigen::ArrayXd> max_lv(params + net.max_logvar_offset(), n_y);
  const Eigen::Map<const Eigen::ArrayXd> min_lv(params + net.min_logvar_offset(), n_y);
  MlpCache cache;
  net.mlp.forward(params, x, &cache);
  const Eigen::ArrayXXd error = cache.output().topRows(n_y).array() - y.array();
  const BoundedLogvar b = bound_logvar(cache.output().bottomRows(n_y).array(), max_lv, min_lv);
  const Eigen::ArrayXXd inv_var = (-b.lv).exp();
  double loss = c * (error.square() * inv_var + b.lv).sum() + bound_weight * (max_lv.sum() - min_lv.sum());
  for (int l = 0; l < net.mlp.num_layers(); ++l) {
    const Eigen::Map<const Eigen::VectorXd> w(params + net.mlp.weight_offset(l),
                                              net.mlp.layer_inputs(l) * net.mlp.layer_outputs(l));
    loss += 0.5 * weight_decay[l] * w.squaredNorm();
  }
  if (gradient == nullptr) return loss;

  const Eigen::ArrayXXd d_lv = c * (1.0 - error.square() * inv_var);  // dL / d lv
  Eigen::MatrixXd d_out(2 * n_y, x.cols());
  d_out.topRows(n_y) = (2.0 * c * error * inv_var).matrix();
  d_out.bottomRows(n_y) = (d_lv * b.sig_b * b.sig_a).matrix();
  net.mlp.backward(params, cache, d_out, gradient);
  for (int l = 0; l < net.mlp.num_layers(); ++l) {
    const int n_w = net.mlp.layer_inputs(l) * net.mlp.layer_outputs(l);
    Eigen::Map<Eigen::VectorXd> g(gradient + net.mlp.weight_offset(l), n_w);
    g += weight_decay[l] * Eigen::Map<const Eigen::VectorXd>(params + net.mlp.weight_offset(l), n_w);
  }
  Eigen::Map<Eigen::ArrayXd> g_max(gradient + net.max_logvar_offset(), n_y);
  Eigen::Map<Eigen::ArrayXd> g_min(gradient + net.min_logvar_offset(), n_y);
  g_max = (d_lv * b.sig_b * (1.0 - b.sig_a)).rowwise().sum() + bound_weight;
  g_min = (d_lv * (1.0 - b.sig_b)).rowwise().sum() - bound_weight;
  return loss;
}

std::vector<int> uann_hidden(const UannOptions& options, int n_x) {
  if (!options.hidden.empty()) return options.hidden;
  return n_x <= 2 ? std::vector<int>{16, 16, 16} : std::vector<int>{64, 64, 64};
}

TrainedUann train_uann(const PairData& pairs, int n_x, const UannOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  TrainedUann model;
  model.n_in = pairs.n_in;
  model.n_out = pairs.n_out;
  model.n_train = pairs.n;
  model.net = make_probabilistic_net(pairs.n_in, pairs.n_out, uann_hidden(options, n_x));
  const int n = pairs.n;
  const Eigen::Map<const Eigen::MatrixXd> x(pairs.inputs.data(), pairs.n_in, n);
  const Eigen::MatrixXd y = Eigen::Map<const Eigen::MatrixXd>(pairs.targets.data(), n, pairs.n_out).transpose();
  model.input_mean = x.rowwise().mean();
  model.input_std = ((x.colwise() - model.input_mean).array().square().rowwise().sum() / n).sqrt();
  model.output_mean = y.rowwise().mean();
  model.output_scale = ((y.colwise() - model.output_mean).array().square().rowwise().sum() / n).sqrt();
  for (int i = 0; i < pairs.n_in; ++i)
    if (!(model.input_std[i] > 1e-12 * (1 + std::abs(model.input_mean[i])))) model.input_std[i] = 1;
  for (int d = 0; d < pairs.n_out; ++d) model.output_scale[d] = std::max(model.output_scale[d], 1e-9);
  const Eigen::MatrixXd xs = ((x.colwise() - model.input_mean).array().colwise() / model.input_std.array()).matrix();
  const Eigen::MatrixXd ys = ((y.colwise() - model.output_mean).array().colwise() / model.output_scale.array()).matrix();
  const std::vector<double> decay = pets_weight_decays(model.net.mlp.num_layers());

  const int B = std::max(1, options.members);
  model.members.assign(B, {});
  model.final_loss.assign(B, 0.0);
  model.member_seconds.assign(B, 0.0);
  auto train_member = [&](int b) {
    const auto t0 = std::chrono::steady_clock::now();
    std::mt19937_64 rng(mix_seed(options.seed, std::uint64_t(b)));
    std::vector<double> params(model.net.num_parameters()), gradient(params.size());
    initialize_probabilistic_net(model.net, &rng, params.data());
    std::uniform_int_distribution<int> pick(0, n - 1);
    std::vector<int> sample(n);
    for (int& i : sample) i = pick(rng);  // the bootstrap resample
    Adam adam(model.net.num_parameters(), options.adam);
    const int batch = std::max(1, std::min(options.batch, n));
    Eigen::MatrixXd xb, yb;
    size_t at = sample.size();
    for (int step = 0; step < options.steps; ++step) {
      if (at >= sample.size()) {  // a new epoch: reshuffle
        std::shuffle(sample.begin(), sample.end(), rng);
        at = 0;
      }
      const int size = static_cast<int>(std::min<size_t>(batch, sample.size() - at));
      xb.resize(pairs.n_in, size);
      yb.resize(pairs.n_out, size);
      for (int j = 0; j < size; ++j) {
        xb.col(j) = xs.col(sample[at + j]);
        yb.col(j) = ys.col(sample[at + j]);
      }
      at += size;
      probabilistic_loss(model.net, params.data(), xb, yb, decay, options.bound_weight, gradient.data());
      adam.step(params.data(), gradient.data());
    }
    xb.resize(pairs.n_in, n);
    yb.resize(pairs.n_out, n);
    for (int j = 0; j < n; ++j) {
      xb.col(j) = xs.col(sample[j]);
      yb.col(j) = ys.col(sample[j]);
    }
    model.final_loss[b] = probabilistic_loss(model.net, params.data(), xb, yb, decay, options.bound_weight, nullptr);
    model.members[b] = std::move(params);
    model.member_seconds[b] = seconds_since(t0);
  };
  parallel_for(size_t(B), options.threads, [&](size_t member, int) { train_member(int(member)); });
  model.seconds = seconds_since(start);
  return model;
}

void predict_uann_member(const TrainedUann& model, int member, const Eigen::MatrixXd& xu,
                         Eigen::MatrixXd* mean, Eigen::MatrixXd* variance) {
  const Eigen::MatrixXd xs = ((xu.colwise() - model.input_mean).array().colwise() / model.input_std.array()).matrix();
  Eigen::MatrixXd m, lv;
  model.net.predict(model.members[member].data(), xs, &m, &lv);
  *mean = ((m.array().colwise() * model.output_scale.array()).colwise() + model.output_mean.array()).matrix();
  *variance = (lv.array().exp().colwise() * model.output_scale.array().square()).matrix();
}

void predict_uann_average(const TrainedUann& model, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean,
                          Eigen::MatrixXd* variance) {
  const int B = static_cast<int>(model.members.size());
  std::vector<Eigen::MatrixXd> means(B), variances(B);
  for (int b = 0; b < B; ++b) predict_uann_member(model, b, xu, &means[b], &variances[b]);
  *mean = Eigen::MatrixXd::Zero(model.n_out, xu.cols());
  for (int b = 0; b < B; ++b) *mean += means[b] / B;
  // Moment matching: E[var] + Var[mean], summed as non-negative terms.
  *variance = Eigen::MatrixXd::Zero(model.n_out, xu.cols());
  for (int b = 0; b < B; ++b) *variance += (variances[b] + (means[b] - *mean).cwiseAbs2()) / B;
}

OneStepModel uann_one_step_model(const TrainedUann& model, Propagation propagation) {
  if (propagation == Propagation::kAverage)
    return [&model](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean, Eigen::MatrixXd* variance) {
      predict_uann_average(model, xu, mean, variance);
    };
  return [&model](int, const Eigen::MatrixXd& xu, Eigen::MatrixXd* mean, Eigen::MatrixXd* variance) {
    const int B = static_cast<int>(model.members.size()), P = static_cast<int>(xu.cols());
    mean->resize(model.n_out, P);
    variance->resize(model.n_out, P);
    Eigen::MatrixXd group_xu, group_mean, group_var;
    for (int b = 0; b < B; ++b) {
      std::vector<int> bound;
      for (int p = 0; p < P; ++p)
        if (ts_inf_member(p, B) == b) bound.push_back(p);
      if (bound.empty()) continue;
      group_xu.resize(xu.rows(), bound.size());
      for (size_t j = 0; j < bound.size(); ++j) group_xu.col(j) = xu.col(bound[j]);
      predict_uann_member(model, b, group_xu, &group_mean, &group_var);
      for (size_t j = 0; j < bound.size(); ++j) {
        mean->col(bound[j]) = group_mean.col(j);
        variance->col(bound[j]) = group_var.col(j);
      }
    }
  };
}

bool run_uann_baseline(const UannBaselineOptions& options, BaselineResult* result, TrialSet* test,
                       std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (options.uann.members < 1 || options.uann.steps < 1 || options.uann.batch < 1) {
    *error = "--members, --steps and --batch must be >= 1";
    return false;
  }
  if (!check_prediction_options(options.prediction, error)) return false;
  BaselineInputs inputs;
  PairData pairs;
  if (!load_baseline_training(options.train_path, options.test_path, options.scenario_path, "the uANN",
                              &inputs, &pairs, error))
    return false;
  const double load_seconds = seconds_since(start);
  const double train_cpu0 = process_cpu_seconds();
  const TrainedUann model = train_uann(pairs, inputs.scenario.n_x, options.uann);
  const double train_cpu = process_cpu_seconds() - train_cpu0;
  if (!predict_and_score(uann_one_step_model(model, options.propagation), inputs, "uann-baseline",
                         options.train_path, options.test_path, options.scenario_path, options.prediction,
                         result, error)) {
    if (options.propagation == Propagation::kTsInf && error->find("diverged") != std::string::npos)
      *error += " (TS-infinity; the paper fell back on --propagation average)";
    return false;
  }
  std::vector<int> arch = uann_hidden(options.uann, inputs.scenario.n_x);
  arch.push_back(2 * pairs.n_out);
  PredictionReport& r = result->report;
  r.details["uann"] = {{"propagation", propagation_name(options.propagation)},
                       {"propagation_detail", options.propagation == Propagation::kTsInf
                                                  ? "TS-infinity: particle p bound to member p mod B"
                                                  : "moment-matched ensemble mean/variance, sampled per "
                                                    "particle per step"},
                       {"members", options.uann.members},
                       {"architecture", arch},
                       {"hidden_activation", "swish"},
                       {"outputs", "mean and bounded log-variance of standardised dx"},
                       {"adam_steps", options.uann.steps},
                       {"batch", options.uann.batch},
                       {"learning_rate", options.uann.adam.learning_rate},
                       {"weight_decay", pets_weight_decays(model.net.mlp.num_layers())},
                       {"bootstrap", "n draws with replacement per member"},
                       {"training_pairs", model.n_train},
                       {"final_loss", model.final_loss},
                       {"member_seconds", model.member_seconds},
                       {"seed", options.uann.seed}};
  finish_baseline_report(start, load_seconds, model.seconds, train_cpu, &inputs, result, test);
  return true;
}

}  // namespace hgp
