// model_layout.hpp - the model file's arrays, declared once.
//
// Each section kind has a fixed 64-byte head of int32 dims and then its arrays, each at a
// 64-byte-aligned offset from the section start, in the order of its table below. Every
// row is X(type, field, element count): the field name is the member of the spec struct
// (model_spec.hpp) and of the view struct (model_view.hpp) it travels between, and the
// count is an expression of the section's dims. Sizing, writing, reading and validation
// are all generated from these tables (model_writer.cpp, model_loader.cpp), so the file
// format cannot drift from the structs. docs/MODEL_FORMAT.md documents the bytes.
#pragma once

#include <cstdint>

#include "hgp/model_limits.h"

namespace hgp {
namespace layout {

// Section kinds, as stored in the section table.
enum SectionKind : uint32_t {
  kMetadata = 1,     // one: sizes, names, provenance
  kModeGp = 2,       // one per mode, index = mode
  kResetGp = 3,      // one per transition, index = transition
  kGuard = 4,        // one: the SVM
  kTransitions = 5,  // one: the transition table and per-mode tables
};

// ---- Dims heads (int32 each, at the start of the section; the rest of 64 bytes zero) ----

struct MetadataDims {
  int32_t n_x, n_u, n_modes, n_transitions;
  int32_t name_bytes, provenance_bytes, state_names_bytes, action_names_bytes;  // incl. NUL
};
struct GpDims {
  int32_t n_in, n_out, n_inducing;
};
struct GuardDims {
  int32_t n_in, n_sv, n_class;
};
struct TransitionDims {
  int32_t n_modes, n_transitions;
};

// ---- Array tables: X(type, field, count) with the dims' members in scope ----

// Metadata: strings are NUL-terminated; names are joined by '\n'.
#define HGP_METADATA_ARRAYS(X)                    \
  X(char, name, name_bytes)                       \
  X(char, provenance, provenance_bytes)           \
  X(char, state_names, state_names_bytes)         \
  X(char, action_names, action_names_bytes)

// A GP (mode dynamics or reset map); m = n_inducing. Column-major, see model_spec.hpp.
#define HGP_GP_ARRAYS(X)                                      \
  X(double, output_mean, n_out)                               \
  X(double, lengthscale, int64_t(n_in) * n_out)               \
  X(double, signal_var, n_out)                                \
  X(double, noise_var, n_out)                                 \
  X(double, inducing, int64_t(n_in) * n_inducing * n_out)     \
  X(double, weights, int64_t(n_inducing) * n_out)             \
  X(double, chol_kuu, int64_t(n_inducing) * n_inducing * n_out) \
  X(double, chol_b, int64_t(n_inducing) * n_inducing * n_out)

// The guard SVM (libsvm's in-memory model, flattened).
#define HGP_GUARD_ARRAYS(X)                                         \
  X(double, gamma, 1)                                               \
  X(double, input_mean, n_in)                                       \
  X(double, input_std, n_in)                                        \
  X(int32_t, labels, n_class)                                       \
  X(int32_t, n_sv_per_class, n_class)                               \
  X(double, support_vectors, int64_t(n_sv) * n_in)                  \
  X(double, sv_coef, int64_t(n_sv) * (n_class - 1))                 \
  X(double, rho, int64_t(n_class) * (n_class - 1) / 2)

// Transition table and per-mode tables.
#define HGP_TRANSITION_ARRAYS(X)                  \
  X(int32_t, transition_from, n_transitions)      \
  X(int32_t, transition_to, n_transitions)        \
  X(int32_t, transition_count, n_transitions)     \
  X(int32_t, mode_points, n_modes)                \
  X(double, initial_mode_prob, n_modes)

// ---- File header and section table ----

constexpr char kMagic[8] = {'H', 'G', 'P', 'M', 'O', 'D', 'E', 'L'};
constexpr uint32_t kEndianMark = 0x01020304u;  // reads back as 0x04030201 on the other order
constexpr uint32_t kScalarSize = 8;
constexpr int64_t kAlignment = 64;
constexpr int64_t kHeaderBytes = 64;
constexpr int64_t kSectionEntryBytes = 64;
constexpr int64_t kDimsBytes = 64;

// Sanity limits checked before any size is multiplied (so nothing can overflow).
constexpr int32_t kMaxStateDim = HGP_MAX_STATE_DIM;
constexpr int32_t kMaxActionDim = HGP_MAX_ACTION_DIM;
constexpr int32_t kMaxDim = kMaxStateDim + kMaxActionDim;  // GP and guard input/output dims
constexpr uint64_t kMaxFileBytes = HGP_MAX_MODEL_BYTES;
constexpr int32_t kMaxInducing = 65536;    // points per GP
constexpr int32_t kMaxSupportVectors = 1 << 22;
constexpr int32_t kMaxModes = 256;
constexpr int32_t kMaxClasses = kMaxModes;
constexpr int32_t kMaxStringBytes = 1 << 20;

inline int64_t align_up(int64_t offset) { return (offset + kAlignment - 1) / kAlignment * kAlignment; }

}  // namespace layout
}  // namespace hgp
