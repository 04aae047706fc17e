// workspace.cpp - hgp_workspace_size / create / new / free.
#include "workspace.hpp"

#include <algorithm>
#include <cstdlib>
#include <new>

#include "gp_predict.hpp"
#include "guard_linear.hpp"
#include "model_internal.hpp"
#include "svm_guard.hpp"

namespace hgp {

namespace {

constexpr size_t kHeaderBytes = align_up(sizeof(hgp_workspace));
constexpr size_t kMaxWorkspaceBytes = size_t(1) << 40;

bool limits_valid(const hgp_limits& limits) {
  return limits.max_horizon >= 1 && limits.max_horizon <= kMaxHorizonLimit &&
         limits.max_segments >= 1 && limits.max_segments <= kMaxSegmentsLimit &&
         limits.mc_samples >= 1 && limits.mc_samples <= kMaxSamplesLimit;
}

WorkspaceDims make_dims(const ModelView& model, const hgp_limits& limits) {
  WorkspaceDims D;
  D.n = size_t(model.n_x);
  D.nu = size_t(model.n_u);
  D.d = D.n + D.nu;
  D.points = 2 * D.d + 1;
  D.samples = size_t(limits.mc_samples);
  D.segments = size_t(limits.max_segments);
  D.modes = size_t(model.n_modes);
  D.guard_sv = size_t(model.guard.n_sv);
  D.guard_in = size_t(model.guard.n_in);
  const size_t gp_bytes = std::max(gp_predict_scratch_bytes(int(D.d), model.max_inducing, int(D.points), int(D.n)),
                                    gp_linearise_scratch_bytes(int(D.d), model.max_inducing, int(D.n)));
  D.scratch = std::max(gp_bytes, guard_linear_scratch_bytes(model.guard));
  return D;
}

size_t arrays_bytes(const WorkspaceDims& D) {
  size_t total = 0;
#define HGP_SIZE_ARRAY(type, name, count) total += aligned_bytes<type>(count);
  HGP_WORKSPACE_ARRAYS(HGP_SIZE_ARRAY)
#undef HGP_SIZE_ARRAY
  return total;
}

void assign_arrays(const WorkspaceDims& D, uint8_t* base, WorkspaceArrays* arrays) {
  size_t offset = 0;
#define HGP_ASSIGN_ARRAY(type, name, count)                  \
  arrays->name = reinterpret_cast<type*>(base + offset);     \
  offset += aligned_bytes<type>(count);
  HGP_WORKSPACE_ARRAYS(HGP_ASSIGN_ARRAY)
#undef HGP_ASSIGN_ARRAY
}

hgp_status size_for(const hgp_model* model, const hgp_limits* limits, WorkspaceDims* dims,
                    size_t* bytes) {
  if (!model || !limits) return HGP_ERR_NULL_ARGUMENT;
  if (!limits_valid(*limits)) return HGP_ERR_BAD_LIMITS;
  *dims = make_dims(model->view, *limits);
  // Every count is a product of int32 sizes bounded above, so 64-bit sums cannot wrap;
  // the cap keeps absurd limits from looking satisfiable.
  *bytes = kHeaderBytes + arrays_bytes(*dims);
  if (*bytes > kMaxWorkspaceBytes) return HGP_ERR_BAD_LIMITS;
  return HGP_OK;
}

}  // namespace

bool workspace_matches(const hgp_workspace& w, const hgp_model* model) {
  const ModelView& v = model->view;
  return w.n_x == v.n_x && w.n_u == v.n_u && w.n_modes == v.n_modes &&
         w.n_transitions == v.n_transitions && w.max_inducing == v.max_inducing &&
         w.guard_sv == v.guard.n_sv && w.guard_classes == v.guard.n_class &&
         w.model_checksum == v.checksum;
}

}  // namespace hgp

extern "C" hgp_status hgp_workspace_size(const hgp_model* model, const hgp_limits* limits,
                                         size_t* bytes) {
  if (!bytes) return HGP_ERR_NULL_ARGUMENT;
  hgp::WorkspaceDims dims;
  return hgp::size_for(model, limits, &dims, bytes);
}

extern "C" hgp_status hgp_workspace_create(const hgp_model* model, const hgp_limits* limits,
                                           void* memory, size_t bytes,
                                           hgp_workspace** workspace) {
  if (!workspace) return HGP_ERR_NULL_ARGUMENT;
  *workspace = nullptr;
  if (!memory) return HGP_ERR_NULL_ARGUMENT;
  hgp::WorkspaceDims dims;
  size_t needed = 0;
  const hgp_status status = hgp::size_for(model, limits, &dims, &needed);
  if (status != HGP_OK) return status;
  if (reinterpret_cast<uintptr_t>(memory) % hgp::kArenaAlignment != 0) return HGP_ERR_BAD_ALIGNMENT;
  if (bytes < needed) return HGP_ERR_WORKSPACE_TOO_SMALL;

  auto* base = static_cast<uint8_t*>(memory);
  auto* w = new (memory) hgp_workspace();
  const hgp::ModelView& v = model->view;
  w->n_x = v.n_x;
  w->n_u = v.n_u;
  w->n_modes = v.n_modes;
  w->n_transitions = v.n_transitions;
  w->max_inducing = v.max_inducing;
  w->guard_sv = v.guard.n_sv;
  w->guard_classes = v.guard.n_class;
  w->model_checksum = v.checksum;
  w->limits = *limits;
  w->dims = dims;
  w->bytes = needed;
  hgp::assign_arrays(dims, base + hgp::kHeaderBytes, &w->arrays);
  w->scratch = hgp::ScratchArena(w->arrays.scratch, dims.scratch);
  if (v.guard.n_sv > 0) hgp::transpose_support_vectors(v.guard, w->arrays.sv_rows);
  *workspace = w;
  return HGP_OK;
}

extern "C" hgp_status hgp_workspace_new(const hgp_model* model, const hgp_limits* limits,
                                        hgp_workspace** workspace) {
  if (!workspace) return HGP_ERR_NULL_ARGUMENT;
  *workspace = nullptr;
  size_t bytes = 0;
  hgp_status status = hgp_workspace_size(model, limits, &bytes);
  if (status != HGP_OK) return status;
  const size_t rounded = hgp::align_up(bytes);
  void* memory = std::aligned_alloc(hgp::kArenaAlignment, rounded);
  if (!memory) return HGP_ERR_OUT_OF_MEMORY;
  status = hgp_workspace_create(model, limits, memory, rounded, workspace);
  if (status != HGP_OK) {
    std::free(memory);
    return status;
  }
  (*workspace)->owned_memory = memory;
  return HGP_OK;
}

extern "C" void hgp_workspace_free(hgp_workspace* workspace) {
  if (!workspace || !workspace->owned_memory) return;
  void* memory = workspace->owned_memory;
  workspace->~hgp_workspace();
  std::free(memory);
}
