// workspace.hpp - what an hgp_workspace holds: the arrays one rollout needs, carved
// once from caller memory by one table of sizes (HGP_WORKSPACE_ARRAYS), plus a
// scratch arena for the numerical kernels, with its high-water mark.
//
// Layout of the memory: [hgp_workspace header | array rows of the table, each 64-byte
// aligned, in table order | scratch]. Sizing and pointer assignment both walk the
// same table, so they cannot drift apart.
#pragma once

#include <cstddef>
#include <cstdint>

#include "arena.hpp"
#include "hgp/hgp.h"
#include "linearised_propagation.hpp"
#include "model_view.hpp"

namespace hgp {

// Sizes the table is written in, from the model and the limits.
struct WorkspaceDims {
  size_t n = 0;        // n_x
  size_t nu = 0;       // n_u
  size_t d = 0;        // n_x + n_u, the GP and guard input dimension
  size_t points = 0;   // 2 d + 1 sigma points
  size_t samples = 0;  // limits.mc_samples
  size_t segments = 0; // limits.max_segments
  size_t modes = 0;    // n_modes
  size_t guard_sv = 0; // guard support vectors
  size_t guard_in = 0; // guard input dimension
  size_t scratch = 0;  // bytes of scratch (the largest kernel's need)
};

// X(type, name, count): one array of the workspace per row. Children of a step are
// grouped by destination mode: slot (mode * segments + k) is the k-th arrival in mode
// (at most one per component, so segments per mode suffice); pair_cost .. merged_factor
// are the component budget's reduction (mixture_reduction.hpp).
#define HGP_WORKSPACE_ARRAYS(X)                                     \
  X(double, seg_weight, D.segments)                                 \
  X(int32_t, seg_mode, D.segments)                                  \
  X(double, seg_mean, D.segments * D.n)                             \
  X(double, seg_cov, D.segments * D.n * D.n)                        \
  X(double, child_weight, D.modes * D.segments)                     \
  X(double, child_mean, D.modes * D.segments * D.n)                 \
  X(double, child_cov, D.modes * D.segments * D.n * D.n)            \
  X(int32_t, child_count, D.modes)                                  \
  X(double, mode_total, D.modes)                                    \
  X(int32_t, mode_order, D.modes)                                   \
  X(double, x_factor, D.n * D.n)                                    \
  X(double, noise_factor, D.nu * D.nu)                              \
  X(double, joint_mean, D.d)                                        \
  X(double, joint_cov, D.d * D.d)                                   \
  X(double, joint_factor, D.d * D.d)                                \
  X(double, normals, D.d * D.samples)                               \
  X(double, samples, D.d * D.samples)                               \
  X(int32_t, sample_label, D.samples)                               \
  X(int32_t, dest_count, D.modes)                                   \
  X(double, split_mean, D.d)                                        \
  X(double, split_cov, D.d * D.d)                                   \
  X(double, split_factor, D.d * D.d)                                \
  X(double, sigma_points, D.d * D.points)                           \
  X(double, sigma_outputs, D.d * D.points)                          \
  X(double, gp_mean, D.n * D.points)                                \
  X(double, expected_var, D.n)                                      \
  X(double, gp_jacobian, linearised_jacobian_doubles(D.n, D.d))    \
  X(double, linearised_scratch, linearised_moments_scratch(D.n, D.d)) \
  X(double, ut_point_weight, D.points)                              \
  X(double, centre_point_weight, D.points)                          \
  X(double, sv_rows, D.guard_sv * D.guard_in)                       \
  X(double, cost_weight, D.d * D.d)                                 \
  X(double, cost_target, D.d)                                       \
  X(double, cost_scratch, 2 * D.d * D.d + 2 * D.d)                  \
  X(double, pair_cost, D.modes * D.segments * D.segments)           \
  X(double, child_log_det, D.modes * D.segments)                    \
  X(double, pair_weight, 2)                                         \
  X(double, pair_mean, 2 * D.n)                                     \
  X(double, pair_cov, 2 * D.n * D.n)                                \
  X(double, merged_mean, D.n)                                       \
  X(double, merged_cov, D.n * D.n)                                  \
  X(double, merged_factor, D.n * D.n)                               \
  X(uint8_t, scratch, D.scratch)

struct WorkspaceArrays {
#define HGP_DECLARE_ARRAY(type, name, count) type* name = nullptr;
  HGP_WORKSPACE_ARRAYS(HGP_DECLARE_ARRAY)
#undef HGP_DECLARE_ARRAY
};

// Upper bounds on limits accepted by hgp_workspace_size (HGP_ERR_BAD_LIMITS above).
constexpr int32_t kMaxHorizonLimit = 1 << 20;
constexpr int32_t kMaxSegmentsLimit = 1024;
constexpr int32_t kMaxSamplesLimit = 1 << 20;

}  // namespace hgp

struct hgp_workspace {
  // The model it was made for: sizes and checksum (a reload of the same file fits).
  int32_t n_x = 0, n_u = 0, n_modes = 0, n_transitions = 0, max_inducing = 0;
  int32_t guard_sv = 0, guard_classes = 0;
  uint32_t model_checksum = 0;
  hgp_limits limits{};
  hgp::WorkspaceDims dims;
  hgp::WorkspaceArrays arrays;
  hgp::ScratchArena scratch;
  void* owned_memory = nullptr;  // set by hgp_workspace_new
  size_t bytes = 0;              // total, header included
  double last_flops = 0;         // analytic flop count of the last rollout (benchmarks)
  // The linearised guard's record (rollout.cpp, process_segment), kept from one rollout to
  // the next, so a guard it never certifies (the arm's) stays resting instead of being
  // tried again at every rollout's start. It decides which path labels a sample, never
  // the label.
  int32_t guard_linear_misses = 0, guard_linear_rest = 0, guard_linear_rest_length = 0;
};

namespace hgp {

// True when workspace was made for a model of the same sizes and checksum.
bool workspace_matches(const hgp_workspace& workspace, const hgp_model* model);

}  // namespace hgp
