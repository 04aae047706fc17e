// hgp-sim arm --play: publish the arm's state over LCM, ask hgpd for rollouts, score them.
#include "arm_play.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "arm_controller.hpp"
#include "arm_sim.hpp"
#include "hgp/hgp.h"
#include "hgp/robot_state_t.hpp"
#include "output_file.hpp"
#include "request_builder.hpp"
#include "response_encoder.hpp"
#include "rollout_client.hpp"

namespace hgp {

namespace {

using Clock = std::chrono::steady_clock;

int64_t unix_micros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The played controller from step t on: p(x_t) = N(x_t, state_std^2 I) and the policy entries
// t .. t + horizon - 1 of the full scenario (one per predicted transition; hgpd sizes its
// request buffer for max_horizon entries, so one more would not fit at the full horizon).
Scenario scenario_from_step(const Scenario& full, const Eigen::VectorXd& x, int t, int horizon,
                            double state_std) {
  Scenario s = full;
  s.horizon = horizon;
  s.x0_mean.assign(x.data(), x.data() + x.size());
  s.x0_cov.assign(size_t(s.n_x) * s.n_x, 0.0);
  for (int i = 0; i < s.n_x; ++i) s.x0_cov[size_t(i) * s.n_x + i] = state_std * state_std;
  const int steps = horizon;
  const size_t kx = size_t(s.n_u) * s.n_x, uu = size_t(s.n_u) * s.n_u;
  s.policy_steps = steps;
  s.K.assign(full.K.begin() + t * kx, full.K.begin() + (t + steps) * kx);
  s.k.assign(full.k.begin() + size_t(t) * s.n_u, full.k.begin() + size_t(t + steps) * s.n_u);
  s.S.assign(full.S.begin() + t * uu, full.S.begin() + (t + steps) * uu);
  return s;
}

// The model's guard, to name the mode a request starts in: z_t = guard(x_{t-1}, u_{t-1}).
class ModeEstimator {
 public:
  ~ModeEstimator() {
    if (workspace_) hgp_workspace_free(workspace_);
    if (model_) hgp_model_free(model_);
  }
  bool open(const std::string& path, std::string* error) {
    char message[256] = "";
    if (hgp_model_load_file(path.c_str(), &model_, message, sizeof(message)) != HGP_OK) {
      *error = path + ": " + message;
      return false;
    }
    hgp_model_info info;
    hgp_model_get_info(model_, &info);
    if (info.n_x != kArmStateDim || info.n_u != kArmDof) {
      *error = path + ": not an arm model (n_x " + std::to_string(info.n_x) + ", n_u " +
               std::to_string(info.n_u) + ")";
      return false;
    }
    const hgp_limits limits{1, 1, 1};
    if (hgp_workspace_new(model_, &limits, &workspace_) != HGP_OK) {
      *error = path + ": cannot make a workspace";
      return false;
    }
    return true;
  }
  bool ready() const { return model_ != nullptr; }
  int mode_after(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    Eigen::VectorXd xu(x.size() + u.size());
    xu << x, u;
    int32_t mode = -1;
    if (hgp_guard_predict(model_, workspace_, xu.data(), &mode, nullptr) != HGP_OK) return -1;
    return mode;
  }

 private:
  hgp_model* model_ = nullptr;
  hgp_workspace* workspace_ = nullptr;
};

// log N(x; mean, cov) with a jittered Cholesky; -inf when cov is not positive definite.
double log_gaussian(const Eigen::VectorXd& x, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov) {
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (cov + cov.transpose()));
  if (llt.info() != Eigen::Success) return -INFINITY;
  const Eigen::VectorXd z = llt.matrixL().solve(x - mean);
  const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  return -0.5 * (z.squaredNorm() + log_det + x.size() * std::log(2.0 * M_PI));
}

struct Pending {
  int step = 0, horizon = 0, initial_mode = -1;
  Clock::time_point sent;
};

// Scores a reply against the played trial; appends its rows to the CSV log.
void score_reply(const ArmModel& model, mjData* scratch, const ArmTrial& trial, const Pending& p,
                 const hgpd::RolloutResponse& r, double latency_ms, std::ostream* log,
                 ArmPlayRequest* out) {
  out->step = p.step;
  out->horizon = p.horizon;
  out->initial_mode = p.initial_mode;
  out->status = hgpd::response_status_name(r.status);
  out->message = r.message;
  out->latency_ms = latency_ms;
  out->compute_ms = 1e-3 * double(r.compute_us);
  const bool has_mixture = r.status == hgpd::ResponseStatus::kOk ||
                           r.status == hgpd::ResponseStatus::kDegraded ||
                           r.status == hgpd::ResponseStatus::kDeadlineTruncated;
  if (!has_mixture || r.n_x != kArmStateDim) return;
  const int n = kArmStateDim;
  double nll_sum = 0.0, sq_sum = 0.0;
  int scored = 0;
  size_t first = 0;  // index of this step's first component
  Eigen::VectorXd best_mean(n);
  for (int k = 0; k < r.n_steps(); ++k) {
    const int nc = r.n_components[k];
    const int row = p.step + k;
    if (row >= trial.X.rows()) break;
    const Eigen::VectorXd actual = trial.X.row(row).transpose();
    double best_w = -1.0, log_sum = -INFINITY;
    size_t best = first;
    for (int c = 0; c < nc; ++c) {
      const size_t i = first + c;
      const Eigen::Map<const Eigen::VectorXd> mean(r.mean.data() + i * n, n);
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> cov(
          r.cov.data() + i * n * n, n, n);
      if (r.weight[i] > best_w) {
        best_w = r.weight[i];
        best = i;
      }
      if (r.weight[i] <= 0.0) continue;
      const double term = std::log(r.weight[i]) + log_gaussian(actual, mean, cov);
      const double hi = std::max(log_sum, term);
      if (std::isfinite(hi)) log_sum = hi + std::log(std::exp(log_sum - hi) + std::exp(term - hi));
    }
    best_mean = Eigen::Map<const Eigen::VectorXd>(r.mean.data() + best * n, n);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> best_cov(
        r.cov.data() + best * n * n, n, n);
    if (k > 0) {
      nll_sum += -log_sum;
      sq_sum += (best_mean - actual).squaredNorm();
      ++scored;
    }
    if (log) {
      *log << p.step << ',' << row << ',' << r.mode[best] << ',' << best_w << ',' << -log_sum;
      for (int d = 0; d < n; ++d) *log << ',' << best_mean[d];
      for (int d = 0; d < n; ++d) *log << ',' << std::sqrt(std::max(best_cov(d, d), 0.0));
      for (int d = 0; d < n; ++d) *log << ',' << actual[d];
      *log << '\n';
    }
    if (k + 1 == r.n_steps() || row + 1 == trial.X.rows()) {
      Eigen::Vector3d predicted, actual_tip;
      Eigen::Matrix3d rotation;
      arm_tip_kinematics(model, scratch, best_mean.head<kArmDof>(), &predicted, &rotation, nullptr);
      arm_tip_kinematics(model, scratch, actual.head<kArmDof>(), &actual_tip, &rotation, nullptr);
      out->final_tip_error = (predicted - actual_tip).norm();
    }
    first += size_t(nc);
  }
  if (scored > 0) {
    out->nll_mean = nll_sum / scored;
    out->rmse = std::sqrt(sq_sum / (double(scored) * n));
  }
}

}  // namespace

bool run_arm_play(const ArmModel& model, const ArmParams& params_in, const ArmPlayOptions& options,
                  ArmPlayReport* report, std::string* error) {
  ArmParams params = params_in;
  if (options.gain_scale > 0.0) params.test_gain_scale = options.gain_scale;
  const int horizon = params.horizon;
  for (int t : options.request_at)
    if (t < 0 || t >= horizon) {
      *error = "request step " + std::to_string(t) + " is outside 0.." + std::to_string(horizon - 1);
      return false;
    }
  if (!(options.speed > 0.0)) {
    *error = "--speed must be positive";
    return false;
  }

  ArmPlan plan;
  if (!make_arm_plan(model, params, &plan, error)) return false;
  const Scenario scenario = arm_scenario(model, params, plan);
  ArmDataPtr data = make_arm_data(model);
  std::mt19937_64 rng(options.seed ^ 0x706c6179ull);  // "play": its own stream, not a dataset's
  const ArmTrial trial =
      simulate_arm_trial(model, params, plan, params.test_gain_scale, rng, data.get());
  if (trial.warnings > 0 || trial.clipped_controls > 0 || !trial.X.allFinite()) {
    *error = "the played trial failed (MuJoCo warnings " + std::to_string(trial.warnings) +
             ", clipped torques " + std::to_string(trial.clipped_controls) + ")";
    return false;
  }

  ModeEstimator modes;
  if (!options.model_path.empty() && !modes.open(options.model_path, error)) return false;
  lcm::LCM state_lcm(options.lcm_url);
  if (!state_lcm.good()) {
    *error = "cannot open LCM at " + options.lcm_url;
    return false;
  }
  hgpd::RolloutClient client;
  if (!client.open(options.lcm_url, options.lcm_url, error)) return false;

  // The log is kept in memory and written at the end, through the one output-file path.
  if (!options.log_path.empty() && !check_output_path(options.log_path, error)) return false;
  std::unique_ptr<std::ostringstream> log;
  if (!options.log_path.empty()) {
    log = std::make_unique<std::ostringstream>();
    *log << "request_step,step,mode,weight,nll";
    for (const char* kind : {"mean", "std", "actual"})
      for (int d = 0; d < kArmStateDim; ++d) *log << ',' << kind << d;
    *log << '\n';
    log->precision(10);
  }

  ArmPlayReport out;
  out.platform_contact_step = trial.platform_contact_step;
  out.edge_contact_step = trial.edge_contact_step;
  std::map<int64_t, Pending> pending;
  const auto step_wall = std::chrono::duration<double>(params.dt / options.speed);
  const Clock::time_point start = Clock::now();
  ArmDataPtr scratch = make_arm_data(model);

  auto collect = [&]() {
    for (auto it = pending.begin(); it != pending.end();) {
      auto got = client.received().find(it->first);
      if (got == client.received().end()) {
        ++it;
        continue;
      }
      ArmPlayRequest result;
      const double latency_ms =
          std::chrono::duration<double, std::milli>(Clock::now() - it->second.sent).count();
      score_reply(model, scratch.get(), trial, it->second, got->second, latency_ms, log.get(), &result);
      out.requests.push_back(result);
      client.received().erase(got);
      it = pending.erase(it);
    }
  };

  for (int t = 0; t <= horizon; ++t) {
    // Wait for step t's wall time, handling replies meanwhile.
    const Clock::time_point due = start + std::chrono::duration_cast<Clock::duration>(t * step_wall);
    for (;;) {
      const double left_ms = std::chrono::duration<double, std::milli>(due - Clock::now()).count();
      if (left_ms <= 0.0) break;
      client.poll(int(std::ceil(std::min(left_ms, 50.0))));
      collect();
    }

    robot_state_t state;
    state.utime = unix_micros();
    state.step = t;
    state.sim_time = t * params.dt;
    state.n_q = kArmDof;
    state.q.resize(kArmDof);
    state.qdot.resize(kArmDof);
    state.u.resize(kArmDof);
    state.q_reference.resize(kArmDof);
    for (int i = 0; i < kArmDof; ++i) {
      state.q[i] = trial.X(t, i);
      state.qdot[i] = trial.X(t, kArmDof + i);
      state.u[i] = trial.U(t, i);
      state.q_reference[i] = trial.q_reference(t, i);
    }
    for (int i = 0; i < 3; ++i) {
      state.tip_position[i] = trial.F(t, i);
      state.tip_velocity[i] = trial.F(t, 3 + i);
    }
    state.platform_contact = trial.platform_contact_step >= 0 && t >= trial.platform_contact_step;
    state.edge_contact = trial.edge_contact_step >= 0 && t >= trial.edge_contact_step;
    state_lcm.publish(options.state_channel, &state);
    ++out.steps;

    if (std::find(options.request_at.begin(), options.request_at.end(), t) != options.request_at.end()) {
      Pending p;
      p.step = t;
      p.horizon = options.horizon > 0 ? std::min(options.horizon, horizon - t) : horizon - t;
      if (t > 0 && modes.ready())
        p.initial_mode = modes.mode_after(trial.X.row(t - 1).transpose(), trial.U.row(t - 1).transpose());
      hgpd::RequestOptions request_options;
      request_options.initial_mode = p.initial_mode;
      request_options.mc_samples = options.mc_samples;
      request_options.max_components = options.max_components;
      request_options.deadline_us = options.deadline_ms * 1000;
      request_options.seed = int64_t(options.seed) + t;
      const Scenario from_here =
          scenario_from_step(scenario, trial.X.row(t).transpose(), t, p.horizon, options.state_std);
      hgp::rollout_request_t request = hgpd::build_request(from_here, request_options);
      int64_t id = 0;
      p.sent = Clock::now();
      if (!client.send(&request, &id, error)) return false;
      pending[id] = p;
    }
    client.poll(0);
    collect();
  }
  // The trial is over: wait for the replies still outstanding.
  const Clock::time_point give_up = Clock::now() + std::chrono::milliseconds(options.timeout_ms);
  while (!pending.empty() && Clock::now() < give_up) {
    client.poll(50);
    collect();
  }
  for (const auto& [id, p] : pending) {
    ArmPlayRequest missing;
    missing.step = p.step;
    missing.horizon = p.horizon;
    missing.initial_mode = p.initial_mode;
    missing.status = "no reply";
    out.requests.push_back(missing);
  }
  std::sort(out.requests.begin(), out.requests.end(),
            [](const ArmPlayRequest& a, const ArmPlayRequest& b) { return a.step < b.step; });
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  out.malformed_replies = client.malformed_replies();
  if (log && !write_output_file(options.log_path, log->str(), error)) return false;
  *report = std::move(out);
  return true;
}

std::string format_arm_play_report(const ArmPlayReport& r) {
  std::ostringstream s;
  char line[320];
  std::snprintf(line, sizeof(line),
                "played %d steps in %.2f s wall; contacts at steps %d (platform) and %d (edge)\n",
                r.steps, r.wall_seconds, r.platform_contact_step, r.edge_contact_step);
  s << line;
  for (const ArmPlayRequest& q : r.requests) {
    std::snprintf(line, sizeof(line),
                  "  request at step %3d: mode %2d, %3d steps, %s%s%s, latency %.1f ms (compute %.1f ms), "
                  "NLL %.2f, RMSE %.4f, final tip error %.1f mm\n",
                  q.step, q.initial_mode, q.horizon, q.status.c_str(), q.message.empty() ? "" : ": ",
                  q.message.c_str(), q.latency_ms, q.compute_ms, q.nll_mean, q.rmse,
                  1e3 * q.final_tip_error);
    s << line;
  }
  if (r.malformed_replies > 0) s << "  malformed replies: " << r.malformed_replies << "\n";
  return s.str();
}

}  // namespace hgp
