#include "method_comparison.hpp"

#include <algorithm>
#include <cmath>

namespace hgp {
namespace {

bool fail_comparison(std::string* error, const std::string& message) {
  *error = message;
  return false;
}

bool is_number_array(const nlohmann::json& j, size_t n) {
  if (!j.is_array() || j.size() != n) return false;
  for (const auto& v : j)
    if (!v.is_number() || !std::isfinite(v.get<double>())) return false;
  return true;
}

}  // namespace

bool method_track(const nlohmann::json& doc, const std::string& source, MethodTrack* track, std::string* error) {
  const std::string where = source + ": ";
  if (!doc.is_object() || !doc.contains("scenario") || !doc["scenario"].is_object() ||
      !doc["scenario"].contains("n_x") || !doc["scenario"]["n_x"].is_number_integer())
    return fail_comparison(error, where + "not an hgp-train eval/baseline JSON (no scenario.n_x)");
  const int n_x = doc["scenario"]["n_x"].get<int>();
  if (n_x < 1) return fail_comparison(error, where + "scenario.n_x must be >= 1");
  if (!doc.contains("per_step") || !doc["per_step"].is_object() || !doc["per_step"].contains("mixture") ||
      !doc["per_step"]["mixture"].is_array() || doc["per_step"]["mixture"].empty())
    return fail_comparison(error, where + "no per_step.mixture");
  track->label = doc.value("method", std::string("?"));
  track->nll = doc.contains("nll_mean") && doc["nll_mean"].is_number() ? doc["nll_mean"].get<double>() : NAN;
  track->rmse = doc.contains("rmse") && doc["rmse"].is_number() ? doc["rmse"].get<double>() : NAN;
  const nlohmann::json& steps = doc["per_step"]["mixture"];
  track->horizon = int(steps.size()) - 1;
  track->mean.clear();
  track->std_dev.clear();
  for (size_t t = 0; t < steps.size(); ++t) {
    const nlohmann::json& components = steps[t];
    const std::string at = where + "per_step.mixture[" + std::to_string(t) + "]";
    if (!components.is_array() || components.empty()) return fail_comparison(error, at + " has no components");
    const nlohmann::json* best = nullptr;
    double best_weight = -1;
    for (const auto& c : components) {
      if (!c.is_object() || !c.contains("weight") || !c["weight"].is_number() || !c.contains("mean") ||
          !is_number_array(c["mean"], size_t(n_x)) || !c.contains("cov") || !c["cov"].is_array() ||
          c["cov"].size() != size_t(n_x))
        return fail_comparison(error, at + ": a component without weight, mean (" + std::to_string(n_x) + ") or cov");
      for (const auto& row : c["cov"])
        if (!is_number_array(row, size_t(n_x))) return fail_comparison(error, at + ": a covariance row is not " + std::to_string(n_x) + " numbers");
      if (c["weight"].get<double>() > best_weight) {  // the first of equal weights, as RMSE takes it
        best_weight = c["weight"].get<double>();
        best = &c;
      }
    }
    std::vector<double> mean(static_cast<size_t>(n_x)), std_dev(static_cast<size_t>(n_x));
    for (int i = 0; i < n_x; ++i) {
      mean[size_t(i)] = (*best)["mean"][size_t(i)].get<double>();
      std_dev[size_t(i)] = std::sqrt(std::max(0.0, (*best)["cov"][size_t(i)][size_t(i)].get<double>()));
    }
    track->mean.push_back(mean);
    track->std_dev.push_back(std_dev);
  }
  return true;
}

bool comparison_plot_data(const std::vector<MethodTrack>& methods, const std::vector<int>& dims, double dt,
                          const TrialSet& test, const std::string& title, nlohmann::json* data, std::string* error) {
  if (methods.empty()) return fail_comparison(error, "no method to compare");
  const size_t n_x = methods[0].mean.front().size();
  for (const MethodTrack& m : methods)
    if (m.mean.front().size() != n_x)
      return fail_comparison(error, m.label + " predicts " + std::to_string(m.mean.front().size()) + " state dimensions, " +
                             methods[0].label + " " + std::to_string(n_x));
  if (test.n_x != int(n_x))
    return fail_comparison(error, "the test trials have n_x = " + std::to_string(test.n_x) + ", the predictions " +
                           std::to_string(n_x));
  if (dims.empty()) return fail_comparison(error, "no dimension to draw");
  for (int d : dims)
    if (d < 0 || size_t(d) >= n_x)
      return fail_comparison(error, "dimension " + std::to_string(d) + " outside 0.." + std::to_string(n_x - 1));
  nlohmann::json out;
  out["title"] = title;
  out["dt"] = dt;
  out["dims"] = dims;
  int longest = 0;
  nlohmann::json tracks = nlohmann::json::array();
  for (const MethodTrack& m : methods) {
    longest = std::max(longest, m.horizon);
    nlohmann::json mean = nlohmann::json::array(), sd = nlohmann::json::array();
    for (int d : dims) {
      nlohmann::json mean_d = nlohmann::json::array(), sd_d = nlohmann::json::array();
      for (size_t t = 0; t < m.mean.size(); ++t) {
        mean_d.push_back(m.mean[t][size_t(d)]);
        sd_d.push_back(m.std_dev[t][size_t(d)]);
      }
      mean.push_back(mean_d);
      sd.push_back(sd_d);
    }
    tracks.push_back({{"label", m.label}, {"nll", m.nll}, {"rmse", m.rmse}, {"mean", mean}, {"std", sd}});
  }
  out["methods"] = tracks;
  nlohmann::json trials = nlohmann::json::array();
  for (const Trial& trial : test.trials) {
    nlohmann::json per_dim = nlohmann::json::array();
    const int steps = std::min(trial.steps(), longest + 1);
    for (int d : dims) {
      nlohmann::json v = nlohmann::json::array();
      for (int t = 0; t < steps; ++t) v.push_back(trial.X(t, d));
      per_dim.push_back(v);
    }
    trials.push_back(per_dim);
  }
  out["test"] = trials;
  *data = std::move(out);
  return true;
}

}  // namespace hgp
