// model_writer.cpp - serialises a ModelSpec to the v1 file format. The section bodies
// are generated from the tables in model_layout.hpp; the finished bytes are run through
// the loader's validation, so the writer can never emit a file the loader refuses.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "crc32.hpp"
#include "hgp/hgp.h"
#include "model_spec.hpp"
#include "model_layout.hpp"
#include "output_file.hpp"

namespace hgp {
namespace {

using layout::align_up;

struct Section {
  uint32_t kind = 0;
  uint32_t index = 0;
  std::vector<uint8_t> bytes;
};

// Uniform access to a field that is either a vector or a single scalar (the guard's gamma).
template <typename T>
const T* field_data(const std::vector<T>& v) { return v.data(); }
template <typename T>
int64_t field_count(const std::vector<T>& v) { return static_cast<int64_t>(v.size()); }
inline const double* field_data(const double& scalar) { return &scalar; }
inline int64_t field_count(const double&) { return 1; }

// Flat forms of the spec parts that are not already arrays.
struct MetadataFields {
  std::vector<char> name, provenance, state_names, action_names;
};
struct TransitionFields {
  std::vector<int32_t> transition_from, transition_to, transition_count, mode_points;
  std::vector<double> initial_mode_prob;
};

std::vector<char> c_string(const std::string& s) {
  std::vector<char> out(s.begin(), s.end());
  out.push_back('\0');
  return out;
}

std::string join_lines(const std::vector<std::string>& names) {
  std::string joined;
  for (size_t i = 0; i < names.size(); ++i) joined += (i ? "\n" : "") + names[i];
  return joined;
}

// Sizes the section from the table, then copies the dims head and every array into place.
// `fields` must have a member per table row; the dims' members must be in scope.
#define HGP_SIZE_ROW(type, field, count) offset = align_up(offset) + int64_t(count) * int64_t(sizeof(type));
#define HGP_COPY_ROW(type, field, count)                                                    \
  offset = align_up(offset);                                                                \
  if (field_count(fields.field) != int64_t(count)) {                                        \
    *error = std::string(what) + ": " #field " has " + std::to_string(field_count(fields.field)) + \
             " elements, expected " + std::to_string(int64_t(count));                       \
    return false;                                                                           \
  }                                                                                         \
  if (int64_t(count) > 0)                                                                   \
    std::memcpy(section->bytes.data() + offset, field_data(fields.field), size_t(count) * sizeof(type)); \
  offset += int64_t(count) * int64_t(sizeof(type));
#define HGP_WRITE_SECTION(TABLE)                                                            \
  int64_t offset = layout::kDimsBytes;                                                      \
  TABLE(HGP_SIZE_ROW)                                                                       \
  section->bytes.assign(size_t(align_up(offset)), 0);                                       \
  std::memcpy(section->bytes.data(), &dims, sizeof(dims));                                  \
  offset = layout::kDimsBytes;                                                              \
  TABLE(HGP_COPY_ROW)                                                                       \
  return true;

bool dims_in_range(int64_t value, int64_t lo, int64_t hi, const char* what, const char* name,
                   std::string* error) {
  if (value >= lo && value <= hi) return true;
  *error = std::string(what) + ": " + name + " = " + std::to_string(value) + " outside [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return false;
}

bool write_metadata(const ModelSpec& spec, Section* section, std::string* error) {
  const char* what = "metadata";
  MetadataFields fields{c_string(spec.name), c_string(spec.provenance),
                        c_string(join_lines(spec.state_names)), c_string(join_lines(spec.action_names))};
  const int32_t name_bytes = int32_t(fields.name.size());
  const int32_t provenance_bytes = int32_t(fields.provenance.size());
  const int32_t state_names_bytes = int32_t(fields.state_names.size());
  const int32_t action_names_bytes = int32_t(fields.action_names.size());
  if (name_bytes > 64) {
    *error = "metadata: name longer than 63 bytes";
    return false;
  }
  if (!dims_in_range(spec.n_x, 1, layout::kMaxStateDim, what, "n_x", error) ||
      !dims_in_range(spec.n_u, 1, layout::kMaxActionDim, what, "n_u", error))
    return false;
  for (int64_t bytes : {int64_t(provenance_bytes), int64_t(state_names_bytes), int64_t(action_names_bytes)})
    if (!dims_in_range(bytes, 1, layout::kMaxStringBytes, what, "string bytes", error)) return false;
  layout::MetadataDims dims{spec.n_x, spec.n_u, int32_t(spec.mode_gp.size()), int32_t(spec.transitions.size()),
                            name_bytes, provenance_bytes, state_names_bytes, action_names_bytes};
  section->kind = layout::kMetadata;
  HGP_WRITE_SECTION(HGP_METADATA_ARRAYS)
}

bool write_transitions(const ModelSpec& spec, Section* section, std::string* error) {
  const char* what = "transitions";
  TransitionFields fields;
  for (const TransitionSpec& t : spec.transitions) {
    fields.transition_from.push_back(t.from);
    fields.transition_to.push_back(t.to);
    fields.transition_count.push_back(t.count);
  }
  fields.mode_points = spec.mode_points;
  if (fields.mode_points.empty()) fields.mode_points.assign(spec.mode_gp.size(), 0);
  fields.initial_mode_prob = spec.initial_mode_prob;
  const int32_t n_modes = int32_t(spec.mode_gp.size());
  const int32_t n_transitions = int32_t(spec.transitions.size());
  layout::TransitionDims dims{n_modes, n_transitions};
  section->kind = layout::kTransitions;
  HGP_WRITE_SECTION(HGP_TRANSITION_ARRAYS)
}

bool write_gp(const GpSpec& fields, uint32_t kind, uint32_t index, const char* what, Section* section,
              std::string* error) {
  const int32_t n_in = fields.n_in, n_out = fields.n_out, n_inducing = fields.n_inducing;
  if (!dims_in_range(n_in, 1, layout::kMaxDim, what, "n_in", error) ||
      !dims_in_range(n_out, 1, layout::kMaxDim, what, "n_out", error) ||
      !dims_in_range(n_inducing, 1, layout::kMaxInducing, what, "n_inducing", error))
    return false;
  layout::GpDims dims{n_in, n_out, n_inducing};
  section->kind = kind;
  section->index = index;
  HGP_WRITE_SECTION(HGP_GP_ARRAYS)
}

bool write_guard(const SvmSpec& fields, Section* section, std::string* error) {
  const char* what = "guard";
  const int32_t n_in = fields.n_in, n_sv = fields.n_sv, n_class = fields.n_class;
  if (!dims_in_range(n_in, 1, layout::kMaxDim, what, "n_in", error) ||
      !dims_in_range(n_sv, 0, layout::kMaxSupportVectors, what, "n_sv", error) ||
      !dims_in_range(n_class, 1, layout::kMaxClasses, what, "n_class", error))
    return false;
  layout::GuardDims dims{n_in, n_sv, n_class};
  section->kind = layout::kGuard;
  HGP_WRITE_SECTION(HGP_GUARD_ARRAYS)
}

#undef HGP_SIZE_ROW
#undef HGP_COPY_ROW
#undef HGP_WRITE_SECTION

}  // namespace

// Declared in model_loader.cpp: the validation every loaded file passes.
hgp_status validate_model_bytes(const uint8_t* bytes, size_t size, std::string* error);

bool write_model(const ModelSpec& spec, std::vector<uint8_t>* bytes, std::string* error) {
  std::string local_error;
  if (!error) error = &local_error;
  if (!bytes) {
    *error = "write_model: no output buffer";
    return false;
  }
  if (spec.mode_gp.empty() || spec.mode_gp.size() > size_t(layout::kMaxModes)) {
    *error = "model: mode count " + std::to_string(spec.mode_gp.size()) + " outside [1, " +
             std::to_string(layout::kMaxModes) + "]";
    return false;
  }
  std::vector<Section> sections(3);
  if (!write_metadata(spec, &sections[0], error) || !write_transitions(spec, &sections[1], error) ||
      !write_guard(spec.guard, &sections[2], error))
    return false;
  for (size_t i = 0; i < spec.mode_gp.size(); ++i) {
    const std::string what = "mode GP " + std::to_string(i);
    sections.emplace_back();
    if (!write_gp(spec.mode_gp[i], layout::kModeGp, uint32_t(i), what.c_str(), &sections.back(), error))
      return false;
  }
  for (size_t i = 0; i < spec.transitions.size(); ++i) {
    const std::string what = "reset GP " + std::to_string(i);
    sections.emplace_back();
    if (!write_gp(spec.transitions[i].reset, layout::kResetGp, uint32_t(i), what.c_str(), &sections.back(), error))
      return false;
  }

  const int64_t table_bytes = int64_t(sections.size()) * layout::kSectionEntryBytes;
  int64_t offset = align_up(layout::kHeaderBytes + table_bytes);
  std::vector<int64_t> offsets;
  for (const Section& s : sections) {
    offsets.push_back(offset);
    offset = align_up(offset + int64_t(s.bytes.size()));
  }
  const int64_t file_bytes = offset;
  bytes->assign(size_t(file_bytes), 0);
  uint8_t* out = bytes->data();
  for (size_t i = 0; i < sections.size(); ++i) {
    std::memcpy(out + offsets[i], sections[i].bytes.data(), sections[i].bytes.size());
    uint8_t* entry = out + layout::kHeaderBytes + int64_t(i) * layout::kSectionEntryBytes;
    store_le<uint32_t>(entry + 0, sections[i].kind);
    store_le<uint32_t>(entry + 4, sections[i].index);
    store_le<uint64_t>(entry + 8, uint64_t(offsets[i]));
    store_le<uint64_t>(entry + 16, uint64_t(sections[i].bytes.size()));
    store_le<uint32_t>(entry + 24, crc32(sections[i].bytes.data(), sections[i].bytes.size()));
  }
  std::memcpy(out, layout::kMagic, sizeof(layout::kMagic));
  store_le<uint32_t>(out + 8, HGP_FORMAT_VERSION);
  store_le<uint32_t>(out + 12, layout::kEndianMark);
  store_le<uint32_t>(out + 16, layout::kScalarSize);
  store_le<uint32_t>(out + 20, uint32_t(sections.size()));
  store_le<uint64_t>(out + 24, uint64_t(file_bytes));
  store_le<uint32_t>(out + 32, crc32(out + layout::kHeaderBytes, size_t(table_bytes)));
  store_le<uint32_t>(out + 36, crc32(out, 36));

  if (validate_model_bytes(out, bytes->size(), error) != HGP_OK) {
    bytes->clear();
    return false;
  }
  return true;
}

bool save_model(const ModelSpec& spec, const std::string& path, std::string* error) {
  std::string local_error;
  if (!error) error = &local_error;
  std::vector<uint8_t> bytes;
  if (!write_model(spec, &bytes, error)) return false;
  // Through a temporary and a rename, so a reader (hgpd's SIGHUP reload) never sees a
  // half-written file.
  return write_output_file(path, bytes.data(), bytes.size(), error);
}

}  // namespace hgp
