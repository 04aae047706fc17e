// plan_cost.hpp - the cost hgp-plan minimises, as hgpd's batch request states it (hgp.h,
// hgp_cost): quadratic (x - x*_t)' Q (x - x*_t) + u' R u, or saturating
// 1 - exp(-(x - x*_t)' W (x - x*_t) / 2), summed over t = 0..horizon.
//
// From a cost file (--cost FILE; hgp-sim arm writes tip_cost.json):
//   {"kind": "quadratic" | "saturating",
//    "x_target": [[..n_x..], ..],      one row for every step, or horizon + 1 rows (x*_t)
//    "x_weight": [[..n_x..] x n_x],    Q or W, symmetric
//    "u_weight": [[..n_u..] x n_u]}    optional, quadratic only: R (u* = 0)
// or from --target X and --action-weight r: Q = I, R = r I, one target.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hgp/rollout_batch_request_t.hpp"

namespace hgpd {

struct PlanCost {
  int8_t kind = hgp::rollout_batch_request_t::COST_QUADRATIC;
  std::vector<std::vector<double>> x_target;  // (1 or horizon + 1) x n_x
  std::vector<std::vector<double>> x_weight;  // n_x x n_x
  std::vector<std::vector<double>> u_weight;  // n_u x n_u, or empty: no action term
};

// False with a one-line *error ("FILE: ...") for a file that is not this schema or does not
// fit (n_x, n_u, horizon). PSD-ness is hgpd's check (it refuses with the field's name).
bool read_plan_cost(const std::string& path, int n_x, int n_u, int horizon, PlanCost* cost, std::string* error);

PlanCost target_plan_cost(const std::vector<double>& target, int n_u, double action_weight);

// Sets the request's cost fields (kind, targets, weights; u* = 0).
void set_request_cost(const PlanCost& cost, hgp::rollout_batch_request_t* request);

nlohmann::json plan_cost_json(const PlanCost& cost);

}  // namespace hgpd
