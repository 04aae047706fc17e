// warm_start.cpp - see warm_start.hpp.
#include "warm_start.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "hgp/hgp.h"
#include "model_internal.hpp"

namespace hgp {
namespace {

GpWarmStart copy_gp(const GpView& g) {
  GpWarmStart w;
  for (int d = 0; d < g.n_out; ++d) {
    GpHyper h;
    h.lengthscale.assign(g.lengthscale + size_t(d) * g.n_in, g.lengthscale + size_t(d + 1) * g.n_in);
    h.signal_var = g.signal_var[d];
    h.noise_var = g.noise_var[d];
    w.hyper.push_back(h);
  }
  w.n_inducing = g.n_inducing;
  w.inducing.assign(g.inducing, g.inducing + size_t(g.n_in) * g.n_inducing * g.n_out);
  return w;
}

// The number after `key` in the provenance, 0 if absent or not positive.
double recorded_value(const std::string& provenance, const std::string& key) {
  const size_t at = provenance.find(key);
  if (at == std::string::npos) return 0;
  const double value = std::strtod(provenance.c_str() + at + key.size(), nullptr);
  return std::isfinite(value) && value > 0 ? value : 0;
}

struct ModelFree {
  void operator()(hgp_model* m) const { hgp_model_free(m); }
};
struct WorkspaceFree {
  void operator()(hgp_workspace* w) const { hgp_workspace_free(w); }
};

}  // namespace

bool load_warm_start(const std::string& path, const TrialSet& data, WarmStart* warm, std::string* error) {
  hgp_model* raw = nullptr;
  char message[512] = {0};
  if (hgp_model_load_file(path.c_str(), &raw, message, sizeof message) != HGP_OK) {
    *error = "--warm-start: " + (message[0] ? std::string(message) : path + ": not a model file");
    return false;
  }
  std::unique_ptr<hgp_model, ModelFree> model(raw);
  const ModelView& v = model->view;
  if (v.n_x != data.n_x || v.n_u != data.n_u) {
    *error = "--warm-start " + path + ": model n_x " + std::to_string(v.n_x) + " n_u " + std::to_string(v.n_u) +
             ", data n_x " + std::to_string(data.n_x) + " n_u " + std::to_string(data.n_u);
    return false;
  }
  *warm = WarmStart{};
  warm->path = path;
  warm->n_x = v.n_x;
  warm->n_u = v.n_u;
  warm->n_modes = v.n_modes;
  for (int i = 0; i < v.n_modes; ++i) warm->mode_gp.push_back(copy_gp(v.mode_gp[i]));
  for (int t = 0; t < v.n_transitions; ++t) {
    warm->transition.emplace_back(v.transition_from[t], v.transition_to[t]);
    warm->reset_gp.push_back(copy_gp(v.reset_gp[t]));
  }
  const std::string provenance = v.provenance;
  const size_t guard_at = provenance.find("; guard C ");
  if (guard_at != std::string::npos) {
    warm->guard_c = recorded_value(provenance.substr(guard_at), "guard C ");
    warm->guard_gamma = recorded_value(provenance.substr(guard_at), " gamma ");
  }

  // Step 1: the old guard labels the new rows.
  hgp_limits limits{1, 1, 1};
  hgp_workspace* raw_ws = nullptr;
  if (hgp_workspace_new(model.get(), &limits, &raw_ws) != HGP_OK) {
    *error = "--warm-start " + path + ": no workspace for its guard";
    return false;
  }
  std::unique_ptr<hgp_workspace, WorkspaceFree> workspace(raw_ws);
  std::vector<double> xu(size_t(v.n_x + v.n_u));
  for (const Trial& trial : data.trials) {
    const size_t first = warm->row_labels.size();
    warm->row_labels.push_back(0);
    for (int t = 0; t + 1 < trial.steps(); ++t) {
      for (int i = 0; i < v.n_x; ++i) xu[size_t(i)] = trial.X(t, i);
      for (int i = 0; i < v.n_u; ++i) xu[size_t(v.n_x + i)] = trial.U(t, i);
      int32_t label = 0;
      if (hgp_guard_predict(model.get(), workspace.get(), xu.data(), &label, nullptr) != HGP_OK ||
          label < 0 || label >= v.n_modes)
        label = 0;
      warm->row_labels.push_back(label);
    }
    if (trial.steps() > 1) warm->row_labels[first] = warm->row_labels[first + 1];
  }
  return true;
}

std::vector<int> match_modes(const std::vector<int>& old_labels, const std::vector<int>& new_labels, int n_old,
                             int n_new) {
  std::vector<std::vector<int>> count(size_t(n_new), std::vector<int>(size_t(std::max(n_old, 0)), 0));
  for (size_t r = 0; r < old_labels.size() && r < new_labels.size(); ++r)
    if (old_labels[r] >= 0 && old_labels[r] < n_old && new_labels[r] >= 0 && new_labels[r] < n_new)
      ++count[size_t(new_labels[r])][size_t(old_labels[r])];
  std::vector<int> match(size_t(n_new), -1);
  for (int j = 0; j < n_new; ++j) {
    int best = 0;
    for (int i = 0; i < n_old; ++i)
      if (count[size_t(j)][size_t(i)] > best) {
        best = count[size_t(j)][size_t(i)];
        match[size_t(j)] = i;
      }
  }
  return match;
}

// log2 of a recorded value, back on the search's half-step lattice when the provenance's six
// digits only rounded it off (2^-9 is recorded as 0.00195312).
double recorded_log2(double value) {
  const double exact = std::log2(value), lattice = std::round(2 * exact) / 2;
  return std::fabs(exact - lattice) < 1e-4 ? lattice : exact;
}

void centre_guard_grid(const WarmStart& warm, GuardTrainOptions* options) {
  if (!(warm.guard_c > 0 && warm.guard_gamma > 0)) return;
  const double c = recorded_log2(warm.guard_c), g = recorded_log2(warm.guard_gamma);
  options->log2_c = {c - 1, c, c + 1};
  options->log2_gamma = {g - 1, g, g + 1};
}

}  // namespace hgp
