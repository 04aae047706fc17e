// A given time-varying linear policy run in the true simulators (hgp-sim --policy): the
// scenario file's policy, u_t = clip(K_t x_t + k_t + e_t, u_min, u_max), e_t ~ N(0, S_t).
// The policy file is a scenario file (offline_trainer/io/scenario.hpp): the schema hgpd and
// hgp-train eval read, so one file is both predicted and simulated; its p(x_0) is not used
// (each simulator draws its own true initial state).
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "scenario.hpp"

namespace hgp {

// What a policy must match to run in an experiment.
struct PolicyShape {
  const char* experiment;  // named in errors
  int n_x, n_u, horizon;
  double dt;
};

class LinearPolicy {
 public:
  // False with a one-line *error ("FILE: ...") when the file does not read as a scenario or
  // its sizes, horizon or dt differ from the experiment's.
  bool load(const std::string& path, const PolicyShape& shape, std::string* error);

  // u_t for state x (n_x); draws n_u standard normals from rng for e_t = L_t z (L_t L_t' = S_t)
  // and adds to *clipped the entries the bounds changed.
  Eigen::VectorXd act(int t, const Eigen::VectorXd& x, std::mt19937_64& rng, int* clipped) const;

  const Scenario& scenario() const { return scenario_; }

 private:
  Scenario scenario_;
  std::vector<Eigen::MatrixXd> noise_factor_;  // L_t per policy step
};

}  // namespace hgp
