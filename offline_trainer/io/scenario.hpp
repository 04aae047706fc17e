// Scenario files: the JSON contract of docs/DESIGN.md section 2. A scenario is everything a
// long-term prediction needs besides the model: p(x_0), the policy and the horizon.
//
//   {
//     "x0_mean": [m_0, ..., m_{n_x-1}],                    // (n_x)
//     "x0_cov":  [[...], ...],                             // (n_x x n_x), list of rows, symmetric PSD
//     "horizon": 75,                                       // steps to predict, integer >= 1
//     "dt": 0.05,                                          // seconds per step, > 0
//     "policy": {                                          // u_t = K_t x_t + k_t + e_t, e_t ~ N(0, S_t)
//       "K": [[...], ...],                                 // (n_u x n_x), or a list of them, one per step
//       "k": [...],                                        // (n_u), or a list of them
//       "S": [[...], ...],                                 // (n_u x n_u) symmetric PSD, or a list of them
//       "u_min": [...], "u_max": [...]                     // optional (n_u) clipping bounds
//     }
//   }
//
// K, k and S are each either one value (time-invariant) or a list of one per step; a
// time-invariant one next to lists is repeated for every step (a PD controller tracking a
// reference has a constant K and S but a k per step). Lists must be equally long and hold at
// least `horizon` entries (entry t is used at step t).
//
// Reading is strict: a missing, unknown or duplicated key, a wrong shape, a value that is not a
// number, a number that is not finite or larger in magnitude than kScenarioMaxMagnitude, a
// non-symmetric or non-PSD covariance, a horizon outside 1..kMaxScenarioHorizon, dt <= 0 or
// u_min > u_max, a file over kMaxScenarioBytes or not a regular file is an error whose
// one-line message names the field, e.g. "scenario.json: policy.S[3] is not positive semi-definite".
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "hgp/hgp.h"

namespace hgp {

// Largest magnitude accepted for any number. Scores square the distance of a prediction
// from the data and square the scores again (their spread): with x0_mean = 1e100 the NLL
// reached 7e201 and its spread overflowed. No robot's states, gains or covariances come
// near 1e12, and its fourth power still fits a double.
constexpr double kScenarioMaxMagnitude = 1e12;
// Longest horizon accepted: a longer one is a typo more often than a plan (and would keep
// a rollout busy for a long time).
constexpr int kMaxScenarioHorizon = 10000;
// Largest scenario file (a time-varying policy of kMaxScenarioHorizon steps fits).
constexpr uint64_t kMaxScenarioBytes = uint64_t(256) << 20;

using RowMajorMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A scenario in flat row-major storage, so that hgp_policy and hgp_rollout_request can point
// straight into it (see fill_hgp_policy). Use the accessors for Eigen views.
struct Scenario {
  int n_x = 0;                 // state dimension
  int n_u = 0;                 // action dimension
  std::vector<double> x0_mean; // (n_x)
  std::vector<double> x0_cov;  // (n_x x n_x) row-major, symmetric PSD
  int horizon = 0;             // steps to predict, >= 1
  double dt = 0.0;             // seconds per step, > 0

  int policy_steps = 0;        // 1 = time-invariant, else >= horizon (entry t used at step t)
  std::vector<double> K;       // (policy_steps x n_u x n_x) row-major gains
  std::vector<double> k;       // (policy_steps x n_u) offsets
  std::vector<double> S;       // (policy_steps x n_u x n_u) row-major noise covariances
  std::vector<double> u_min;   // (n_u) or empty = no lower bound
  std::vector<double> u_max;   // (n_u) or empty = no upper bound

  Eigen::Map<const Eigen::VectorXd> mean() const;
  Eigen::Map<const RowMajorMatrixXd> cov() const;
  // Policy entry used at step t (clamped to entry 0 when time-invariant). t in [0, policy_steps)
  // or any t >= 0 when policy_steps == 1.
  Eigen::Map<const RowMajorMatrixXd> gain(int t) const;     // (n_u x n_x)
  Eigen::Map<const Eigen::VectorXd> offset(int t) const;    // (n_u)
  Eigen::Map<const RowMajorMatrixXd> noise_cov(int t) const; // (n_u x n_u)
};

// Builds a time-invariant scenario (policy_steps = 1, no bounds) from Eigen values.
// Does not validate; call validate_scenario.
Scenario make_time_invariant_scenario(const Eigen::VectorXd& x0_mean,
                                      const Eigen::MatrixXd& x0_cov, int horizon, double dt,
                                      const Eigen::MatrixXd& K, const Eigen::VectorXd& k,
                                      const Eigen::MatrixXd& S);

// Checks every invariant listed at the top of this file on an in-memory scenario (sizes of the
// flat arrays included). Returns false with a one-line *error naming the field.
bool validate_scenario(const Scenario& scenario, std::string* error);

// Parses JSON text; `source` names it in error messages (a path or "<string>").
bool parse_scenario(const std::string& text, const std::string& source, Scenario* out,
                    std::string* error);

// Reads and validates the file at `path` into *out (replaced). On failure returns false with
// a one-line *error "PATH: what is wrong" and leaves *out empty.
bool read_scenario(const std::string& path, Scenario* out, std::string* error);

// JSON text of a scenario: matrices one row per line, every double in the shortest form that
// reads back to the same bits (at most %.17g). K, k, S are written time-invariant when
// policy_steps == 1, else as lists. Validates first.
bool format_scenario(const Scenario& scenario, std::string* text, std::string* error);

// Validates and writes `scenario` to `path`; false with a one-line *error on failure.
bool write_scenario(const std::string& path, const Scenario& scenario, std::string* error);

// Points *policy into scenario's storage (valid while scenario lives and is not resized).
void fill_hgp_policy(const Scenario& scenario, hgp_policy* policy);

}  // namespace hgp
