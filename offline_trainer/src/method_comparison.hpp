// method_comparison.hpp - the paper's Fig. 4b / 6b: several methods' long-term predictions of
// the same test trials side by side. Each method is one `hgp-train eval` or `baseline` JSON
// (its per_step.mixture); per step it contributes the most likely component's mean and
// standard deviation (the highest weight; the component RMSE scores).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trial_csv.hpp"

namespace hgp {

struct MethodTrack {
  std::string label;                         // the JSON's "method", or --label
  double nll = 0, rmse = 0;                  // the JSON's headline scores
  int horizon = 0;
  std::vector<std::vector<double>> mean;     // (steps x n_x) of the most likely component
  std::vector<std::vector<double>> std_dev;  // (steps x n_x) its marginal standard deviations
};

// One method from an eval/baseline JSON document; `source` names it in errors. False with a
// one-line *error when the document lacks a field or its shapes do not fit.
bool method_track(const nlohmann::json& doc, const std::string& source, MethodTrack* track, std::string* error);

// The figure's data: methods (same n_x and dt; horizons may differ) against the test trials,
// one panel per dimension of `dims` (each < n_x). False with a one-line *error otherwise.
bool comparison_plot_data(const std::vector<MethodTrack>& methods, const std::vector<int>& dims, double dt,
                          const TrialSet& test, const std::string& title, nlohmann::json* data, std::string* error);

}  // namespace hgp
