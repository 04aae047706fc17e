// plan_cost.cpp - hgp-plan's cost: its file, its defaults, its request fields.
#include "plan_cost.hpp"

#include <cmath>

#include "input_file.hpp"

namespace hgpd {

namespace {

constexpr uint64_t kMaxCostFileBytes = uint64_t(64) << 20;

// A rows x cols matrix of finite numbers (rows 0: any count >= 1).
bool read_matrix(const nlohmann::json& value, size_t rows, size_t cols, const std::string& name,
                 std::vector<std::vector<double>>* out, std::string* error) {
  if (!value.is_array() || value.empty() || (rows && value.size() != rows)) {
    *error = name + " must be a list of " + (rows ? std::to_string(rows) : std::string("one or more")) + " rows";
    return false;
  }
  out->clear();
  for (size_t r = 0; r < value.size(); ++r) {
    const nlohmann::json& row = value[r];
    if (!row.is_array() || row.size() != cols) {
      *error = name + "[" + std::to_string(r) + "] must hold " + std::to_string(cols) + " numbers";
      return false;
    }
    std::vector<double> values;
    for (const auto& v : row) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) {
        *error = name + "[" + std::to_string(r) + "] holds a value that is not a finite number";
        return false;
      }
      values.push_back(v.get<double>());
    }
    out->push_back(std::move(values));
  }
  return true;
}

bool symmetric(const std::vector<std::vector<double>>& m) {
  for (size_t i = 0; i < m.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (std::fabs(m[i][j] - m[j][i]) > 1e-9 * (1.0 + std::fabs(m[i][j]))) return false;
  return true;
}

}  // namespace

bool read_plan_cost(const std::string& path, int n_x, int n_u, int horizon, PlanCost* cost, std::string* error) {
  std::string text;
  if (!hgp::read_input_file(path, kMaxCostFileBytes, &text, error)) return false;
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  auto fail = [&](const std::string& what) {
    *error = path + ": " + what;
    return false;
  };
  if (doc.is_discarded() || !doc.is_object()) return fail("not a JSON object");
  for (const auto& [key, value] : doc.items())
    if (key != "kind" && key != "x_target" && key != "x_weight" && key != "u_weight") return fail("unknown key " + key);
  PlanCost c;
  if (!doc.contains("kind") || !doc["kind"].is_string()) return fail("kind must be \"quadratic\" or \"saturating\"");
  const std::string kind = doc["kind"];
  if (kind == "quadratic") c.kind = hgp::rollout_batch_request_t::COST_QUADRATIC;
  else if (kind == "saturating") c.kind = hgp::rollout_batch_request_t::COST_SATURATING;
  else return fail("kind must be \"quadratic\" or \"saturating\", got \"" + kind + "\"");
  std::string what;
  if (!doc.contains("x_target") || !read_matrix(doc["x_target"], 0, size_t(n_x), "x_target", &c.x_target, &what))
    return fail(doc.contains("x_target") ? what : "x_target is missing");
  if (c.x_target.size() != 1 && c.x_target.size() < size_t(horizon) + 1)
    return fail("x_target has " + std::to_string(c.x_target.size()) + " rows: one, or horizon + 1 = " +
                std::to_string(horizon + 1));
  c.x_target.resize(c.x_target.size() == 1 ? 1 : size_t(horizon) + 1);
  if (!doc.contains("x_weight") || !read_matrix(doc["x_weight"], size_t(n_x), size_t(n_x), "x_weight", &c.x_weight, &what))
    return fail(doc.contains("x_weight") ? what : "x_weight is missing");
  if (!symmetric(c.x_weight)) return fail("x_weight is not symmetric");
  if (doc.contains("u_weight")) {
    if (c.kind != hgp::rollout_batch_request_t::COST_QUADRATIC) return fail("u_weight is for the quadratic cost only");
    if (!read_matrix(doc["u_weight"], size_t(n_u), size_t(n_u), "u_weight", &c.u_weight, &what)) return fail(what);
    if (!symmetric(c.u_weight)) return fail("u_weight is not symmetric");
  }
  *cost = std::move(c);
  return true;
}

PlanCost target_plan_cost(const std::vector<double>& target, int n_u, double action_weight) {
  PlanCost c;
  const size_t n = target.size();
  c.x_target = {target};
  c.x_weight.assign(n, std::vector<double>(n, 0.0));
  for (size_t i = 0; i < n; ++i) c.x_weight[i][i] = 1.0;
  if (action_weight > 0) {
    c.u_weight.assign(size_t(n_u), std::vector<double>(size_t(n_u), 0.0));
    for (int a = 0; a < n_u; ++a) c.u_weight[size_t(a)][size_t(a)] = action_weight;
  }
  return c;
}

void set_request_cost(const PlanCost& cost, hgp::rollout_batch_request_t* b) {
  b->cost_kind = cost.kind;
  b->n_targets = int32_t(cost.x_target.size());
  b->x_target = cost.x_target;
  b->x_weight = cost.x_weight;
  b->n_u_target = 0;
  b->u_target.assign(size_t(b->n_targets), {});
  b->n_u_weight = int32_t(cost.u_weight.size());
  b->u_weight = cost.u_weight;
}

nlohmann::json plan_cost_json(const PlanCost& cost) {
  nlohmann::json j;
  j["kind"] = cost.kind == hgp::rollout_batch_request_t::COST_QUADRATIC ? "quadratic" : "saturating";
  j["x_target"] = cost.x_target;
  j["x_weight"] = cost.x_weight;
  if (!cost.u_weight.empty()) j["u_weight"] = cost.u_weight;
  return j;
}

}  // namespace hgpd
