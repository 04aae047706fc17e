// serving_model.hpp - one loaded model with everything sized for it: a workspace and a
// result buffer per worker, the request limits, the calibrated cost model. Built whole
// at start and on SIGHUP, then swapped in atomically; immutable while serving (each
// worker touches only its own workspace and result) but for the cost tracker, which
// workers update lock-free.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "cost_model.hpp"
#include "cost_tracker.hpp"
#include "hgp/hgp.h"
#include "request_validator.hpp"

namespace hgpd {

struct ServingLimits {
  int max_horizon = 100;
  int max_components = 4;
  int mc_samples = 256;
  int workers = 1;
};

// How a load may end early: a SIGTERM during start-up or a reload sets `cancel`; a reload
// needs the dimensions of the model it replaces, checked before anything is sized.
struct LoadControl {
  const std::atomic<bool>* cancel = nullptr;
  int32_t required_n_x = 0, required_n_u = 0;  // 0 = any
  double calibration_budget_s = kCalibrationBudgetS;
};

class ServingModel {
 public:
  // Loads, validates, sizes and calibrates. nullptr with a one-line *error on failure.
  static std::shared_ptr<ServingModel> load(const std::string& path, const ServingLimits& limits,
                                            const LoadControl& control, std::string* error);
  static std::shared_ptr<ServingModel> load(const std::string& path, const ServingLimits& limits,
                                            std::string* error) {
    return load(path, limits, LoadControl(), error);
  }
  ~ServingModel();
  ServingModel(const ServingModel&) = delete;
  ServingModel& operator=(const ServingModel&) = delete;

  const hgp_model* model() const { return model_; }
  const hgp_model_info& info() const { return info_; }
  const std::string& path() const { return path_; }
  const RequestLimits& request_limits() const { return request_limits_; }
  const CostModel& cost() const { return cost_; }
  CostTracker& tracker() const { return *tracker_; }
  size_t workspace_bytes() const { return workspace_bytes_; }
  // Worker i's own workspace and result (i < workers).
  hgp_workspace* workspace(int worker) const { return workers_[size_t(worker)].workspace; }
  hgp_rollout_result* result(int worker) const { return &workers_[size_t(worker)].result; }

 private:
  ServingModel() = default;
  struct PerWorker {
    hgp_workspace* workspace = nullptr;
    std::vector<double> result_memory;  // 8-byte aligned
    mutable hgp_rollout_result result{};
  };
  std::string path_;
  hgp_model* model_ = nullptr;
  hgp_model_info info_{};
  RequestLimits request_limits_;
  CostModel cost_;
  std::unique_ptr<CostTracker> tracker_;
  size_t workspace_bytes_ = 0;
  std::vector<PerWorker> workers_;
};

}  // namespace hgpd
