#include "serving_model.hpp"

namespace hgpd {

std::shared_ptr<ServingModel> ServingModel::load(const std::string& path,
                                                 const ServingLimits& limits,
                                                 const LoadControl& control,
                                                 std::string* error) {
  std::shared_ptr<ServingModel> m(new ServingModel());
  m->path_ = path;
  char reason[512] = {0};
  hgp_status status = hgp_model_load_file(path.c_str(), &m->model_, reason, sizeof(reason));
  if (status != HGP_OK) {
    // The loader's messages start with the path already.
    const std::string text = reason[0] ? reason : hgp_status_message(status);
    *error = text.compare(0, path.size(), path) == 0 ? text : path + ": " + text;
    return nullptr;
  }
  hgp_model_get_info(m->model_, &m->info_);
  if ((control.required_n_x && m->info_.n_x != control.required_n_x) ||
      (control.required_n_u && m->info_.n_u != control.required_n_u)) {
    *error = path + ": dimensions changed (n_x " + std::to_string(control.required_n_x) + " -> " +
             std::to_string(m->info_.n_x) + ", n_u " + std::to_string(control.required_n_u) +
             " -> " + std::to_string(m->info_.n_u) + "); restart hgpd to serve it";
    return nullptr;
  }
  RequestLimits& r = m->request_limits_;
  r.n_x = m->info_.n_x;
  r.n_u = m->info_.n_u;
  r.n_modes = m->info_.n_modes;
  r.max_horizon = limits.max_horizon;
  r.max_components = limits.max_components;
  r.max_mc_samples = limits.mc_samples;

  const hgp_limits ws_limits = {limits.max_horizon, limits.max_components, limits.mc_samples};
  status = hgp_workspace_size(m->model_, &ws_limits, &m->workspace_bytes_);
  if (status != HGP_OK) {
    *error = path + ": workspace for the limits: " + hgp_status_message(status);
    return nullptr;
  }
  const size_t result_bytes = hgp_result_size(r.n_x, limits.max_horizon, limits.max_components);
  m->workers_.resize(size_t(limits.workers));
  for (PerWorker& w : m->workers_) {
    status = hgp_workspace_new(m->model_, &ws_limits, &w.workspace);
    if (status == HGP_OK) {
      w.result_memory.resize((result_bytes + 7) / 8);
      status = hgp_result_bind(&w.result, r.n_x, limits.max_horizon, limits.max_components,
                               w.result_memory.data(), w.result_memory.size() * 8);
    }
    if (status != HGP_OK) {
      *error = path + ": worker memory: " + hgp_status_message(status);
      return nullptr;
    }
  }
  if (!calibrate_cost_model(m->model_, m->workers_[0].workspace, &m->workers_[0].result,
                            limits.max_horizon, limits.mc_samples, control.cancel,
                            control.calibration_budget_s, &m->cost_, error)) {
    *error = path + ": " + *error;
    return nullptr;
  }
  m->tracker_.reset(new CostTracker(limits.max_components, r.n_modes));
  return m;
}

ServingModel::~ServingModel() {
  for (PerWorker& w : workers_) hgp_workspace_free(w.workspace);
  hgp_model_free(model_);
}

}  // namespace hgpd
