// tip_cost.json and reference.csv of the arm (arm_tip_cost.hpp).
#include "arm_tip_cost.hpp"

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "output_file.hpp"

namespace hgp {

bool write_arm_tip_cost(const ArmModel& model, const ArmParams& params, const ArmPlan& plan, const std::string& dir,
                        std::string* error) {
  const int steps = params.horizon + 1;
  ArmDataPtr scratch = make_arm_data(model);
  Eigen::Matrix<double, 3, kArmDof> mean_jacobian = Eigen::Matrix<double, 3, kArmDof>::Zero();
  for (int t = 0; t < steps; ++t) {
    Eigen::Vector3d position;
    Eigen::Matrix3d rotation;
    ArmJacobian jacobian;
    arm_tip_kinematics(model, scratch.get(), plan.q_reference.row(t).transpose(), &position, &rotation, &jacobian);
    mean_jacobian += jacobian.topRows<3>() / steps;
  }
  // J'J of the mean Jacobian, not the mean of J_t' J_t: the latter weights what is in one
  // step's null space by the other steps' Jacobians (30 % over the tip error on a test trial).
  Eigen::Matrix<double, kArmDof, kArmDof> q_weight = 1e4 * mean_jacobian.transpose() * mean_jacobian;  // cm^2
  q_weight = (0.5 * (q_weight + q_weight.transpose())).eval();

  nlohmann::json cost;
  cost["kind"] = "quadratic";
  cost["x_target"] = nlohmann::json::array();
  for (int t = 0; t < steps; ++t) {
    nlohmann::json row = nlohmann::json::array();
    for (int i = 0; i < kArmStateDim; ++i) row.push_back(i < kArmDof ? plan.q_reference(t, i) : 0.0);
    cost["x_target"].push_back(row);
  }
  cost["x_weight"] = nlohmann::json::array();
  for (int i = 0; i < kArmStateDim; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < kArmStateDim; ++j) row.push_back(i < kArmDof && j < kArmDof ? q_weight(i, j) : 0.0);
    cost["x_weight"].push_back(row);
  }
  const std::filesystem::path base(dir);
  if (!write_output_file((base / "tip_cost.json").string(), cost.dump(1) + "\n", error)) return false;

  std::string csv = "t,tip_x,tip_y,tip_z";
  for (int i = 0; i < kArmDof; ++i) csv += ",q_ref" + std::to_string(i);
  csv += "\n";
  char number[40];
  for (int t = 0; t < steps; ++t) {
    csv += std::to_string(t);
    for (int i = 0; i < 3; ++i) {
      std::snprintf(number, sizeof number, ",%.17g", plan.tip_reference(t, i));
      csv += number;
    }
    for (int i = 0; i < kArmDof; ++i) {
      std::snprintf(number, sizeof number, ",%.17g", plan.q_reference(t, i));
      csv += number;
    }
    csv += "\n";
  }
  return write_output_file((base / "reference.csv").string(), csv, error);
}

}  // namespace hgp
