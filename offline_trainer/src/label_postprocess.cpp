// Small-cluster reassignment and glitch smoothing (see label_postprocess.hpp).
#include "label_postprocess.hpp"

#include <algorithm>
#include <limits>

namespace hgp {

namespace {

bool fail_postprocess(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "label postprocess: " + message;
  return false;
}

struct Run {
  int label;
  int length;
};

// One left-to-right pass over the runs of one trial; returns the runs relabelled.
int smooth_trial(int* labels, int steps, int max_glitch_length, int* points_smoothed) {
  std::vector<Run> runs;
  for (int t = 0; t < steps; ++t) {
    if (runs.empty() || runs.back().label != labels[t]) runs.push_back({labels[t], 0});
    ++runs.back().length;
  }
  int smoothed = 0;
  size_t i = 1;
  while (i + 1 < runs.size()) {
    if (runs[i].length <= max_glitch_length && runs[i - 1].label == runs[i + 1].label) {
      *points_smoothed += runs[i].length;
      ++smoothed;
      runs[i - 1].length += runs[i].length + runs[i + 1].length;  // merged run keeps its label
      runs.erase(runs.begin() + static_cast<long>(i), runs.begin() + static_cast<long>(i) + 2);
    } else {
      ++i;
    }
  }
  int t = 0;
  for (const Run& run : runs)
    for (int k = 0; k < run.length; ++k) labels[t++] = run.label;
  return smoothed;
}

}  // namespace

bool postprocess_labels(const LabelPostprocessOptions& options, const Eigen::MatrixXd& log_responsibility,
                        const std::vector<int>& trial_lengths, std::vector<int>* labels,
                        LabelPostprocessReport* report, std::string* error) {
  *report = LabelPostprocessReport();
  const int n = static_cast<int>(labels->size());
  long total = 0;
  for (int length : trial_lengths) {
    if (length < 0) return fail_postprocess(error, "negative trial length");
    total += length;
  }
  if (total != n)
    return fail_postprocess(error, "trial lengths sum to " + std::to_string(total) + " but there are " + std::to_string(n) +
                           " labels");
  int n_in = 0;
  for (int label : *labels) {
    if (label < 0) return fail_postprocess(error, "negative label " + std::to_string(label));
    n_in = std::max(n_in, label + 1);
  }
  const bool reassign = options.min_cluster_size > 1;
  if (reassign) {
    if (log_responsibility.rows() != n || log_responsibility.cols() < n_in)
      return fail_postprocess(error, "log_responsibility is " + std::to_string(log_responsibility.rows()) + " x " +
                             std::to_string(log_responsibility.cols()) + ", expected " + std::to_string(n) +
                             " x >= " + std::to_string(n_in));
    n_in = std::max(n_in, static_cast<int>(log_responsibility.cols()));
  }

  // Step 1: dissolve small clusters.
  if (reassign) {
    std::vector<int> counts(n_in, 0);
    for (int label : *labels) ++counts[label];
    std::vector<bool> kept(n_in);
    bool any_kept = false;
    for (int c = 0; c < n_in; ++c) {
      kept[c] = counts[c] >= options.min_cluster_size;
      any_kept = any_kept || kept[c];
    }
    if (!any_kept) kept[std::max_element(counts.begin(), counts.end()) - counts.begin()] = true;
    for (int c = 0; c < n_in; ++c)
      if (!kept[c] && counts[c] > 0) ++report->clusters_dissolved;
    for (int i = 0; i < n; ++i) {
      if (kept[(*labels)[i]]) continue;
      int best = -1;
      double best_value = -std::numeric_limits<double>::infinity();
      for (int c = 0; c < n_in; ++c)
        if (kept[c] && (best < 0 || log_responsibility(i, c) > best_value)) {
          best = c;
          best_value = log_responsibility(i, c);
        }
      (*labels)[i] = best;
      ++report->points_reassigned;
    }
  }

  // Step 2: smooth short glitches within each trial.
  if (options.max_glitch_length > 0) {
    int offset = 0;
    for (int length : trial_lengths) {
      report->glitches_smoothed +=
          smooth_trial(labels->data() + offset, length, options.max_glitch_length, &report->points_smoothed);
      offset += length;
    }
  }

  // Renumber by first appearance.
  report->cluster_of_input.assign(n_in, -1);
  for (int& label : *labels) {
    if (report->cluster_of_input[label] < 0) report->cluster_of_input[label] = report->n_clusters++;
    label = report->cluster_of_input[label];
  }
  return true;
}

}  // namespace hgp
