// Loading and checking the arm's MJCF.
#include "arm_model.hpp"

#include <cstdint>
#include <cstring>

#include "data_files.hpp"
#include "input_file.hpp"

namespace hgp {

std::string default_arm_model_path() { return data_file("models/arm_peg.xml"); }

namespace {

constexpr uint64_t kMaxArmModelBytes = uint64_t(16) << 20;  // the MJCF is a few KB

bool find_id(const mjModel* m, int type, const char* name, int* id, std::string* error) {
  *id = mj_name2id(m, type, name);
  if (*id >= 0) return true;
  *error = std::string("model has no ") + (type == mjOBJ_SITE ? "site" : "geom") + " '" + name + "'";
  return false;
}

}  // namespace

bool load_arm_model(const std::string& path, ArmModel* out, std::string* error) {
  *out = ArmModel();
  // MuJoCo opens the path itself: it must be a regular file of a sane size first (a FIFO
  // there would block it).
  InputFile file;
  if (!file.open(path, kMaxArmModelBytes, error)) return false;
  char buffer[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, buffer, sizeof(buffer));
  std::string message = buffer;
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (char& c : message) if (c == '\n') c = ' ';
  if (!m) {
    *error = path + ": " + (message.empty() ? "MuJoCo could not load the model" : message);
    return false;
  }
  ArmModel model;
  model.owner.reset(m);
  model.m = m;
  model.path = path;
  // mj_loadXML reports compiler warnings in the same buffer even when it succeeds.
  if (!message.empty()) {
    *error = path + ": MuJoCo warning: " + message;
    return false;
  }
  if (m->nq != kArmDof || m->nv != kArmDof || m->nu != kArmDof || m->njnt != kArmDof) {
    *error = path + ": expected 7 joints, 7 dofs and 7 actuators, got nq " + std::to_string(m->nq) +
             ", nv " + std::to_string(m->nv) + ", nu " + std::to_string(m->nu);
    return false;
  }
  for (int j = 0; j < kArmDof; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE) {
      *error = path + ": joint " + std::to_string(j) + " is not a hinge";
      return false;
    }
    // Actuator j must drive joint j one to one, so that ctrl[j] is the torque on dof j.
    if (m->actuator_trntype[j] != mjTRN_JOINT || m->actuator_trnid[2 * j] != j ||
        m->actuator_gear[6 * j] != 1.0) {
      *error = path + ": actuator " + std::to_string(j) + " is not a gear-1 motor on joint " +
               std::to_string(j);
      return false;
    }
  }
  std::string what;
  const char* feature_names[kArmFeaturePoints] = {"peg_tip", "flange_x", "flange_y"};
  bool ok = find_id(m, mjOBJ_SITE, "peg_tip", &model.tip_site, &what);
  for (int i = 0; ok && i < kArmFeaturePoints; ++i)
    ok = find_id(m, mjOBJ_SITE, feature_names[i], &model.feature_sites[i], &what);
  ok = ok && find_id(m, mjOBJ_GEOM, "peg", &model.peg_geom, &what) &&
       find_id(m, mjOBJ_GEOM, "platform", &model.platform_geom, &what) &&
       find_id(m, mjOBJ_GEOM, "plate", &model.plate_geom, &what);
  if (!ok) {
    *error = path + ": " + what;
    return false;
  }
  *out = std::move(model);
  return true;
}

int arm_warning_count(const mjData* d) {
  int total = 0;
  for (int i = 0; i < mjNWARNING; ++i) total += d->warning[i].number;
  return total;
}

std::string arm_warning_summary(const mjData* d) {
  static_assert(mjNWARNING == 8, "MuJoCo's warning list changed: update the names");
  static const char* const kNames[mjNWARNING] = {
      "mjWARN_INERTIA", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL", "mjWARN_VGEOMFULL",
      "mjWARN_BADQPOS", "mjWARN_BADQVEL",     "mjWARN_BADQACC",   "mjWARN_BADCTRL"};
  std::string text;
  for (int i = 0; i < mjNWARNING; ++i)
    if (d->warning[i].number > 0)
      text += (text.empty() ? "" : ", ") + std::string(kNames[i]) + " x" +
              std::to_string(d->warning[i].number);
  return text;
}

}  // namespace hgp
