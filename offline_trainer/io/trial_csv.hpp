// Trial data files: the CSV contract of docs/DESIGN.md section 2.
//
//   trial,t,x0,...,x{n_x-1},u0,...,u{n_u-1}[,f0,...,f{n_f-1}]
//
// One row per time step. Rows are grouped by trial (a trial id never reappears after another
// trial's rows), t counts 0,1,2,... within each trial, and every trial has at least 2 steps (one
// transition x_t -> x_{t+1}). The optional f columns are the clustering features (for the arm:
// positions and velocities of three points on the end effector). Columns appear in exactly this
// order; a missing, extra, duplicated or unknown column is an error, never silently dropped.
//
// Numbers are read locale-independently; NaN and Inf are rejected. A file holds at most
// kMaxTrialCsvBytes, n_x at most HGP_MAX_STATE_DIM, n_u HGP_MAX_ACTION_DIM and n_f
// kMaxFeatureColumns (hgp/model_limits.h: the largest model hgp loads), checked on the header
// before any row is read. The writer prints every value with %.17g so that write -> read
// reproduces each double bit for bit.
#pragma once

#include <cstdint>

#include "hgp/model_limits.h"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace hgp {

constexpr uint64_t kMaxTrialCsvBytes = uint64_t(1) << 30;  // 1 GiB
constexpr int kMaxFeatureColumns = HGP_MAX_STATE_DIM + HGP_MAX_ACTION_DIM;
// Largest magnitude training accepts (check_trainable_values): squares and sums of the data
// must stay finite, and no robot's states, actions or features come near it.
constexpr double kMaxTrainableValue = 1e12;


// One temporally ordered trial. Row t of every matrix is time step t.
struct Trial {
  std::int64_t id = 0;  // the value of the "trial" column
  Eigen::MatrixXd X;    // (T x n_x) states
  Eigen::MatrixXd U;    // (T x n_u) actions
  Eigen::MatrixXd F;    // (T x n_f) clustering features; T x 0 when the file has no f columns

  int steps() const { return static_cast<int>(X.rows()); }
};

// All trials of one file, in file order.
struct TrialSet {
  int n_x = 0;  // state dimension (number of x columns)
  int n_u = 0;  // action dimension (number of u columns)
  int n_f = 0;  // feature dimension (number of f columns), 0 when absent
  std::vector<Trial> trials;

  // Sum of steps over all trials (the number of data rows).
  int total_steps() const;
};

// Reads `path` into `*out` (replaced, not appended to). On failure returns false, leaves `*out`
// empty and sets `*error` to one line "PATH:LINE:COL: what is wrong" (LINE and COL 1-based,
// COL counts comma-separated fields; omitted where they do not apply, e.g. an empty file).
bool read_trial_csv(const std::string& path, TrialSet* out, std::string* error);

// The same from the text of a file held in memory; `name` stands for PATH in messages.
bool read_trial_csv_text(const std::string& text, const std::string& name, TrialSet* out,
                         std::string* error);

// Checks the invariants the reader guarantees: n_x, n_u >= 1, n_f >= 0, matrix shapes match the
// dimensions, each trial has >= 2 steps, ids are unique, every value is finite.
bool validate_trial_set(const TrialSet& set, std::string* error);

// False with a one-line *error naming the trial, step and column of the first value whose
// magnitude is over kMaxTrainableValue (the file format itself takes any finite double).
bool check_trainable_values(const TrialSet& set, std::string* error);

// Writes `set` to `path` in the contract format (f columns only when n_f > 0), values with
// %.17g. Validates first; returns false with a one-line `*error` on invalid input or I/O failure.
bool write_trial_csv(const std::string& path, const TrialSet& set, std::string* error);

}  // namespace hgp
