// model_loader.cpp - reads and validates a v1 model file (docs/MODEL_FORMAT.md).
//
// Every byte of the file is accounted for: the header fields and reserved bytes, the
// section table (CRC'd), each section (CRC'd; its size must equal what its dims imply
// through the tables of model_layout.hpp) and the zero padding between them. Every
// count is range-checked before it is multiplied, every index is checked against what
// it refers to (MuJoCo's mj_validateReferences), and every double must be finite.
// Allocation happens here, once; after load the model is immutable.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "byte_order.hpp"
#include "crc32.hpp"
#include "gp_predict.hpp"
#include "hgp/hgp.h"
#include "input_file.hpp"
#include "model_internal.hpp"
#include "model_layout.hpp"
#include "shared_kernel.hpp"
#include "svm_guard.hpp"

namespace hgp {
namespace {

using layout::align_up;

struct SectionEntry {
  uint32_t kind = 0, index = 0;
  uint64_t offset = 0, bytes = 0;
  uint32_t crc = 0;
};

// What a successful parse produces: views into the parsed bytes plus derived tables.
struct Parsed {
  ModelView view;
  std::vector<GpView> gp_views;           // modes, then reset maps
  std::vector<int32_t> sv_start;          // (n_class)
  std::vector<int32_t> transition_index;  // (n_modes x n_modes)
  uint32_t file_crc = 0;
};

// Binds a view field to an array in the section, or copies a scalar (the guard's gamma).
template <typename T>
void bind_field(const T*& field, const uint8_t* p) { field = reinterpret_cast<const T*>(p); }
inline void bind_field(double& field, const uint8_t* p) { std::memcpy(&field, p, sizeof(double)); }

std::string section_name(uint32_t kind, uint32_t index) {
  switch (kind) {
    case layout::kMetadata: return "metadata";
    case layout::kTransitions: return "transitions";
    case layout::kGuard: return "guard";
    case layout::kModeGp: return "mode GP " + std::to_string(index);
    case layout::kResetGp: return "reset GP " + std::to_string(index);
    default: return "section of kind " + std::to_string(kind);
  }
}

class Parser {
 public:
  Parser(const uint8_t* bytes, size_t size, std::string* error) : bytes_(bytes), size_(size), error_(error) {}

  // For binding a copy of bytes that already passed: the section CRCs and the file's CRC are
  // not computed again (on a large model they are most of the load time).
  void trust_checksums(uint32_t file_crc) {
    checksums_known_ = true;
    file_crc_ = file_crc;
  }

  // The header alone (its first 64 bytes at bytes_), against the size of the file it opens:
  // a file reader checks this before it reads or allocates the rest.
  hgp_status check_header(uint64_t file_size) {
    file_size_ = file_size;
    return parse_header();
  }

  hgp_status parse(Parsed* out) {
    hgp_status s = parse_header();
    if (s != HGP_OK) return s;
    if ((s = parse_table()) != HGP_OK) return s;
    // Metadata and the transition table first: they give the counts the others are checked against.
    if ((s = parse_metadata(out)) != HGP_OK) return s;
    if ((s = parse_transitions(out)) != HGP_OK) return s;
    if ((s = parse_guard(out)) != HGP_OK) return s;
    if ((s = parse_gps(out)) != HGP_OK) return s;
    out->file_crc = checksums_known_ ? file_crc_ : crc32(bytes_, size_);
    out->view.checksum = out->file_crc;
    out->view.file_bytes = size_;
    return HGP_OK;
  }

 private:
  hgp_status fail(hgp_status status, const std::string& message) {
    if (error_) *error_ = message;
    return status;
  }

  hgp_status parse_header() {
    const uint64_t size = file_size_ ? file_size_ : size_;
    if (size_ < size_t(layout::kHeaderBytes))
      return fail(HGP_ERR_TRUNCATED, "header: file has " + std::to_string(size) + " bytes, the header alone needs 64");
    if (std::memcmp(bytes_, layout::kMagic, sizeof(layout::kMagic)) != 0)
      return fail(HGP_ERR_BAD_MAGIC, "header: bad magic, not an hgp model file");
    const uint32_t endian = load_le<uint32_t>(bytes_ + 12);
    if (endian != layout::kEndianMark)
      return fail(HGP_ERR_BAD_ENDIANNESS, endian == 0x04030201u ? "header: file written with the other byte order"
                                                                 : "header: corrupt endianness mark");
    const uint32_t version = load_le<uint32_t>(bytes_ + 8);
    if (version != HGP_FORMAT_VERSION)
      return fail(HGP_ERR_BAD_VERSION, "header: format version " + std::to_string(version) + ", this library reads " +
                                           std::to_string(HGP_FORMAT_VERSION));
    if (load_le<uint32_t>(bytes_ + 16) != layout::kScalarSize)
      return fail(HGP_ERR_BAD_SCALAR_SIZE, "header: scalar size " + std::to_string(load_le<uint32_t>(bytes_ + 16)) + ", expected 8");
    if (load_le<uint32_t>(bytes_ + 36) != crc32(bytes_, 36)) return fail(HGP_ERR_CHECKSUM, "header: checksum mismatch");
    for (int i = 40; i < layout::kHeaderBytes; ++i)
      if (bytes_[i] != 0) return fail(HGP_ERR_BAD_LAYOUT, "header: reserved bytes are not zero");
    const uint64_t file_bytes = load_le<uint64_t>(bytes_ + 24);
    if (file_bytes > layout::kMaxFileBytes)
      return fail(HGP_ERR_BAD_LAYOUT, "header: says " + std::to_string(file_bytes) + " bytes, over the largest model of " +
                                          std::to_string(layout::kMaxFileBytes) + " (HGP_MAX_MODEL_BYTES)");
    if (file_bytes > size)
      return fail(HGP_ERR_TRUNCATED, "header: file has " + std::to_string(size) + " bytes, header says " + std::to_string(file_bytes));
    if (file_bytes < size)
      return fail(HGP_ERR_BAD_LAYOUT, "header: file has " + std::to_string(size - file_bytes) + " extra bytes after its end");
    section_count_ = load_le<uint32_t>(bytes_ + 20);
    // metadata, transitions, guard, a GP per mode and one per transition
    const uint64_t max_sections = 3u + uint64_t(layout::kMaxModes) * layout::kMaxModes;
    if (section_count_ < 3 || section_count_ > max_sections)
      return fail(HGP_ERR_BAD_LAYOUT, "header: section count " + std::to_string(section_count_) + " outside [3, " +
                                          std::to_string(max_sections) + "]");
    return HGP_OK;
  }

  hgp_status parse_table() {
    const uint64_t table_end = uint64_t(layout::kHeaderBytes) + uint64_t(section_count_) * layout::kSectionEntryBytes;
    if (table_end > size_) return fail(HGP_ERR_TRUNCATED, "section table: ends past the end of the file");
    if (load_le<uint32_t>(bytes_ + 32) != crc32(bytes_ + layout::kHeaderBytes, size_t(table_end) - layout::kHeaderBytes))
      return fail(HGP_ERR_CHECKSUM, "section table: checksum mismatch");
    entries_.resize(section_count_);
    for (uint32_t i = 0; i < section_count_; ++i) {
      const uint8_t* e = bytes_ + layout::kHeaderBytes + uint64_t(i) * layout::kSectionEntryBytes;
      SectionEntry& s = entries_[i];
      s.kind = load_le<uint32_t>(e + 0);
      s.index = load_le<uint32_t>(e + 4);
      s.offset = load_le<uint64_t>(e + 8);
      s.bytes = load_le<uint64_t>(e + 16);
      s.crc = load_le<uint32_t>(e + 24);
      const std::string name = section_name(s.kind, s.index);
      if (s.kind < layout::kMetadata || s.kind > layout::kTransitions)
        return fail(HGP_ERR_BAD_LAYOUT, "section table: entry " + std::to_string(i) + " has unknown kind " + std::to_string(s.kind));
      if (s.offset % layout::kAlignment != 0 || s.bytes % layout::kAlignment != 0 || s.bytes < uint64_t(layout::kDimsBytes))
        return fail(HGP_ERR_BAD_LAYOUT, name + ": offset or size not a multiple of 64");
      if (s.offset < table_end || s.offset > size_ || s.bytes > size_ - s.offset)
        return fail(HGP_ERR_TRUNCATED, name + ": extends past the end of the file");
      for (int k = 28; k < layout::kSectionEntryBytes; ++k)
        if (e[k] != 0) return fail(HGP_ERR_BAD_LAYOUT, "section table: reserved bytes of " + name + " are not zero");
    }
    // Sections in ascending order, no overlap, only zero padding between them.
    std::vector<SectionEntry> sorted = entries_;
    std::sort(sorted.begin(), sorted.end(), [](const SectionEntry& a, const SectionEntry& b) { return a.offset < b.offset; });
    uint64_t cursor = table_end;
    for (const SectionEntry& s : sorted) {
      if (s.offset < cursor) return fail(HGP_ERR_BAD_LAYOUT, section_name(s.kind, s.index) + ": overlaps another section");
      for (uint64_t b = cursor; b < s.offset; ++b)
        if (bytes_[b] != 0) return fail(HGP_ERR_BAD_LAYOUT, "padding before " + section_name(s.kind, s.index) + " is not zero");
      cursor = s.offset + s.bytes;
    }
    for (uint64_t b = cursor; b < size_; ++b)
      if (bytes_[b] != 0) return fail(HGP_ERR_BAD_LAYOUT, "padding after the last section is not zero");
    for (const SectionEntry& s : entries_)
      if (!checksums_known_ && crc32(bytes_ + s.offset, size_t(s.bytes)) != s.crc)
        return fail(HGP_ERR_CHECKSUM, section_name(s.kind, s.index) + ": checksum mismatch");
    index_sections();
    return HGP_OK;
  }

  // One pass over the table: for each kind, the entry of each index and how often it occurs,
  // so each lookup is constant time (a scan per lookup is quadratic in the section count).
  // An index at or past the section count cannot be a needed one: it is left out, and the
  // section it should have been is then missing.
  void index_sections() {
    for (auto& by_index : lookup_) by_index.assign(section_count_, Found{});
    for (const SectionEntry& s : entries_) {
      if (s.index >= section_count_) continue;
      Found& f = lookup_[s.kind - layout::kMetadata][s.index];
      if (!f.entry) f.entry = &s;
      ++f.count;
    }
  }

  // The section of a kind with a given index, which must appear exactly once.
  hgp_status require(uint32_t kind, uint32_t index, const SectionEntry** out) {
    const Found f = index < section_count_ ? lookup_[kind - layout::kMetadata][index] : Found{};
    *out = f.entry;
    if (f.count == 0) return fail(HGP_ERR_BAD_LAYOUT, section_name(kind, index) + ": missing");
    if (f.count > 1) return fail(HGP_ERR_BAD_LAYOUT, section_name(kind, index) + ": appears " + std::to_string(f.count) + " times");
    return HGP_OK;
  }

  hgp_status check_dim(const std::string& what, const char* name, int64_t value, int64_t lo, int64_t hi) {
    if (value >= lo && value <= hi) return HGP_OK;
    return fail(HGP_ERR_BAD_LAYOUT, what + ": " + name + " = " + std::to_string(value) + " outside [" + std::to_string(lo) +
                                        ", " + std::to_string(hi) + "]");
  }

  // Reads a section's dims head; the bytes past the struct must be zero.
  template <typename Dims>
  hgp_status read_dims(const SectionEntry& s, Dims* dims) {
    std::memcpy(dims, bytes_ + s.offset, sizeof(Dims));
    for (size_t b = sizeof(Dims); b < size_t(layout::kDimsBytes); ++b)
      if (bytes_[s.offset + b] != 0) return fail(HGP_ERR_BAD_LAYOUT, section_name(s.kind, s.index) + ": dims head padding is not zero");
    return HGP_OK;
  }

  hgp_status check_finite(const std::string& what, const char* field, const double* p, int64_t n) {
    for (int64_t i = 0; i < n; ++i)
      if (!std::isfinite(p[i])) return fail(HGP_ERR_BAD_VALUE, what + ": " + field + "[" + std::to_string(i) + "] is not finite");
    return HGP_OK;
  }
  hgp_status check_finite(const std::string&, const char*, const int32_t*, int64_t) { return HGP_OK; }
  hgp_status check_finite(const std::string&, const char*, const char*, int64_t) { return HGP_OK; }
  hgp_status check_finite(const std::string& what, const char* field, const double& v, int64_t) {
    return check_finite(what, field, &v, 1);
  }

// Walks a section's table: checks its size against the dims, binds each field of `target`
// and checks every double is finite. The dims' members and `s`, `what` must be in scope.
#define HGP_SIZE_ROW(type, field, count) expected = align_up(expected) + int64_t(count) * int64_t(sizeof(type));
#define HGP_BIND_ROW(type, field, count)                                         \
  offset = align_up(offset);                                                     \
  bind_field(target.field, bytes_ + s.offset + offset);                          \
  if ((status = check_finite(what, #field, target.field, int64_t(count))) != HGP_OK) return status; \
  offset += int64_t(count) * int64_t(sizeof(type));
#define HGP_READ_SECTION(TABLE)                                                  \
  int64_t expected = layout::kDimsBytes;                                         \
  TABLE(HGP_SIZE_ROW)                                                            \
  if (uint64_t(align_up(expected)) != s.bytes)                                   \
    return fail(HGP_ERR_BAD_LAYOUT, what + ": has " + std::to_string(s.bytes) + " bytes, its dims imply " + \
                                        std::to_string(align_up(expected)));     \
  int64_t offset = layout::kDimsBytes;                                           \
  hgp_status status = HGP_OK;                                                    \
  TABLE(HGP_BIND_ROW)                                                            \
  (void)status;

  hgp_status parse_metadata(Parsed* out) {
    const SectionEntry* sp = nullptr;
    hgp_status st = require(layout::kMetadata, 0, &sp);
    if (st != HGP_OK) return st;
    const SectionEntry& s = *sp;
    const std::string what = "metadata";
    layout::MetadataDims dims;
    if ((st = read_dims(s, &dims)) != HGP_OK) return st;
    if ((st = check_dim(what, "n_x", dims.n_x, 1, layout::kMaxStateDim)) != HGP_OK ||
        (st = check_dim(what, "n_u", dims.n_u, 1, layout::kMaxActionDim)) != HGP_OK ||
        (st = check_dim(what, "n_modes", dims.n_modes, 1, layout::kMaxModes)) != HGP_OK ||
        (st = check_dim(what, "n_transitions", dims.n_transitions, 0, int64_t(dims.n_modes) * (dims.n_modes - 1))) != HGP_OK ||
        (st = check_dim(what, "name bytes", dims.name_bytes, 1, 64)) != HGP_OK ||
        (st = check_dim(what, "provenance bytes", dims.provenance_bytes, 1, layout::kMaxStringBytes)) != HGP_OK ||
        (st = check_dim(what, "state name bytes", dims.state_names_bytes, 1, layout::kMaxStringBytes)) != HGP_OK ||
        (st = check_dim(what, "action name bytes", dims.action_names_bytes, 1, layout::kMaxStringBytes)) != HGP_OK)
      return st;
    const int32_t name_bytes = dims.name_bytes, provenance_bytes = dims.provenance_bytes;
    const int32_t state_names_bytes = dims.state_names_bytes, action_names_bytes = dims.action_names_bytes;
    struct {
      const char* name;
      const char* provenance;
      const char* state_names;
      const char* action_names;
    } target{};
    HGP_READ_SECTION(HGP_METADATA_ARRAYS)
    const std::pair<const char*, int32_t> strings[] = {{target.name, name_bytes},
                                                       {target.provenance, provenance_bytes},
                                                       {target.state_names, state_names_bytes},
                                                       {target.action_names, action_names_bytes}};
    for (const auto& [text, length] : strings)
      if (text[length - 1] != '\0') return fail(HGP_ERR_BAD_LAYOUT, what + ": a string is not NUL-terminated");
    if ((st = check_names(what, "state", target.state_names, dims.n_x)) != HGP_OK ||
        (st = check_names(what, "action", target.action_names, dims.n_u)) != HGP_OK)
      return st;
    ModelView& v = out->view;
    v.n_x = dims.n_x;
    v.n_u = dims.n_u;
    v.n_modes = dims.n_modes;
    v.n_transitions = dims.n_transitions;
    v.name = target.name;
    v.provenance = target.provenance;
    v.state_names = target.state_names;
    v.action_names = target.action_names;
    return HGP_OK;
  }

  // Names joined by '\n': none at all, or exactly one non-empty name per dimension.
  hgp_status check_names(const std::string& what, const char* kind, const char* joined, int32_t expected) {
    if (joined[0] == '\0') return HGP_OK;
    int64_t names = 1;
    bool empty_name = joined[0] == '\n';
    for (const char* c = joined; *c; ++c)
      if (*c == '\n') {
        ++names;
        if (c[1] == '\n' || c[1] == '\0') empty_name = true;
      }
    if (names != expected)
      return fail(HGP_ERR_BAD_LAYOUT, what + ": " + std::to_string(names) + " " + kind + " names for " +
                                          std::to_string(expected) + " dimensions (give none or one each)");
    if (empty_name) return fail(HGP_ERR_BAD_LAYOUT, what + ": an empty " + std::string(kind) + " name");
    return HGP_OK;
  }

  hgp_status parse_transitions(Parsed* out) {
    const SectionEntry* sp = nullptr;
    hgp_status st = require(layout::kTransitions, 0, &sp);
    if (st != HGP_OK) return st;
    const SectionEntry& s = *sp;
    const std::string what = "transitions";
    layout::TransitionDims dims;
    if ((st = read_dims(s, &dims)) != HGP_OK) return st;
    ModelView& target = out->view;
    if (dims.n_modes != target.n_modes || dims.n_transitions != target.n_transitions)
      return fail(HGP_ERR_BAD_LAYOUT, what + ": mode or transition count differs from the metadata");
    const int32_t n_modes = dims.n_modes, n_transitions = dims.n_transitions;
    HGP_READ_SECTION(HGP_TRANSITION_ARRAYS)
    out->transition_index.assign(size_t(n_modes) * n_modes, -1);
    for (int32_t t = 0; t < n_transitions; ++t) {
      const int32_t from = target.transition_from[t], to = target.transition_to[t];
      const std::string entry = what + ": transition " + std::to_string(t);
      if (from < 0 || from >= n_modes || to < 0 || to >= n_modes)
        return fail(HGP_ERR_BAD_LAYOUT, entry + " refers to a mode outside [0, " + std::to_string(n_modes) + ")");
      if (from == to) return fail(HGP_ERR_BAD_LAYOUT, entry + " goes from a mode to itself");
      if (target.transition_count[t] < 0) return fail(HGP_ERR_BAD_VALUE, entry + " has a negative count");
      int32_t& slot = out->transition_index[size_t(from) * n_modes + to];
      if (slot >= 0) return fail(HGP_ERR_BAD_LAYOUT, entry + " duplicates transition " + std::to_string(slot));
      slot = t;
    }
    double total = 0;
    for (int32_t i = 0; i < n_modes; ++i) {
      if (target.mode_points[i] < 0) return fail(HGP_ERR_BAD_VALUE, what + ": negative point count of mode " + std::to_string(i));
      if (target.initial_mode_prob[i] < 0 || target.initial_mode_prob[i] > 1)
        return fail(HGP_ERR_BAD_VALUE, what + ": initial probability of mode " + std::to_string(i) + " outside [0, 1]");
      total += target.initial_mode_prob[i];
    }
    if (std::fabs(total - 1) > 1e-9) return fail(HGP_ERR_BAD_VALUE, what + ": initial mode probabilities sum to " + std::to_string(total));
    return HGP_OK;
  }

  hgp_status parse_guard(Parsed* out) {
    const SectionEntry* sp = nullptr;
    hgp_status st = require(layout::kGuard, 0, &sp);
    if (st != HGP_OK) return st;
    const SectionEntry& s = *sp;
    const std::string what = "guard";
    layout::GuardDims dims;
    if ((st = read_dims(s, &dims)) != HGP_OK) return st;
    const int32_t n_xu = out->view.n_x + out->view.n_u;
    if (dims.n_in != n_xu) return fail(HGP_ERR_BAD_LAYOUT, what + ": input dimension " + std::to_string(dims.n_in) + ", model has n_x + n_u = " + std::to_string(n_xu));
    if ((st = check_dim(what, "n_class", dims.n_class, 1, out->view.n_modes)) != HGP_OK ||
        (st = check_dim(what, "n_sv", dims.n_sv, dims.n_class == 1 ? 0 : 1, layout::kMaxSupportVectors)) != HGP_OK)
      return st;
    const int32_t n_in = dims.n_in, n_sv = dims.n_sv, n_class = dims.n_class;
    SvmView& target = out->view.guard;
    target.n_in = n_in;
    target.n_sv = n_sv;
    target.n_class = n_class;
    HGP_READ_SECTION(HGP_GUARD_ARRAYS)
    if (n_class > 1 && !(target.gamma > 0)) return fail(HGP_ERR_BAD_VALUE, what + ": gamma is not positive");
    for (int32_t i = 0; i < n_in; ++i)
      if (!(target.input_std[i] > 0)) return fail(HGP_ERR_BAD_VALUE, what + ": input_std[" + std::to_string(i) + "] is not positive");
    std::vector<bool> seen(size_t(out->view.n_modes), false);
    int64_t total = 0;
    out->sv_start.assign(size_t(n_class), 0);
    for (int32_t c = 0; c < n_class; ++c) {
      const int32_t label = target.labels[c];
      if (label < 0 || label >= out->view.n_modes)
        return fail(HGP_ERR_BAD_LAYOUT, what + ": label " + std::to_string(label) + " is not a mode");
      if (seen[size_t(label)]) return fail(HGP_ERR_BAD_LAYOUT, what + ": label " + std::to_string(label) + " appears twice");
      seen[size_t(label)] = true;
      if (target.n_sv_per_class[c] < 0) return fail(HGP_ERR_BAD_LAYOUT, what + ": negative support-vector count");
      out->sv_start[size_t(c)] = int32_t(total);
      total += target.n_sv_per_class[c];
    }
    if (total != n_sv)
      return fail(HGP_ERR_BAD_LAYOUT, what + ": per-class support vectors add up to " + std::to_string(total) + ", not " + std::to_string(n_sv));
    return HGP_OK;
  }

  hgp_status parse_gp(const SectionEntry& s, GpView* gp) {
    const std::string what = section_name(s.kind, s.index);
    layout::GpDims dims;
    hgp_status st = read_dims(s, &dims);
    if (st != HGP_OK) return st;
    const int32_t n_xu = n_x_ + n_u_;
    if (dims.n_in != n_xu || dims.n_out != n_x_)
      return fail(HGP_ERR_BAD_LAYOUT, what + ": maps " + std::to_string(dims.n_in) + " -> " + std::to_string(dims.n_out) +
                                          " dims, the model needs " + std::to_string(n_xu) + " -> " + std::to_string(n_x_));
    if ((st = check_dim(what, "n_inducing", dims.n_inducing, 1, layout::kMaxInducing)) != HGP_OK) return st;
    const int32_t n_in = dims.n_in, n_out = dims.n_out, n_inducing = dims.n_inducing;
    GpView& target = *gp;
    target.n_in = n_in;
    target.n_out = n_out;
    target.n_inducing = n_inducing;
    HGP_READ_SECTION(HGP_GP_ARRAYS)
    for (int32_t d = 0; d < n_out; ++d) {
      if (!(target.signal_var[d] > 0) || !(target.noise_var[d] > 0))
        return fail(HGP_ERR_BAD_VALUE, what + ": signal or noise variance of output " + std::to_string(d) + " is not positive");
      for (int32_t i = 0; i < n_in; ++i)
        if (!(target.lengthscale[int64_t(d) * n_in + i] > 0))
          return fail(HGP_ERR_BAD_VALUE, what + ": a lengthscale of output " + std::to_string(d) + " is not positive");
      const int64_t block = int64_t(n_inducing) * n_inducing * d;
      for (int32_t j = 0; j < n_inducing; ++j)
        if (!(target.chol_kuu[block + int64_t(j) * n_inducing + j] > 0) || !(target.chol_b[block + int64_t(j) * n_inducing + j] > 0))
          return fail(HGP_ERR_BAD_VALUE, what + ": a Cholesky factor of output " + std::to_string(d) + " has a non-positive diagonal");
    }
    return HGP_OK;
  }

  hgp_status parse_gps(Parsed* out) {
    n_x_ = out->view.n_x;
    n_u_ = out->view.n_u;
    const int32_t n_modes = out->view.n_modes, n_transitions = out->view.n_transitions;
    if (section_count_ != uint32_t(3 + n_modes + n_transitions))
      return fail(HGP_ERR_BAD_LAYOUT, "section table: " + std::to_string(section_count_) + " sections, the model needs " +
                                          std::to_string(3 + n_modes + n_transitions));
    out->gp_views.assign(size_t(n_modes + n_transitions), GpView{});
    int32_t max_inducing = 0;
    for (int32_t i = 0; i < n_modes + n_transitions; ++i) {
      const bool is_mode = i < n_modes;
      const SectionEntry* s = nullptr;
      hgp_status st = require(is_mode ? layout::kModeGp : layout::kResetGp, uint32_t(is_mode ? i : i - n_modes), &s);
      if (st != HGP_OK) return st;
      if ((st = parse_gp(*s, &out->gp_views[size_t(i)])) != HGP_OK) return st;
      max_inducing = std::max(max_inducing, out->gp_views[size_t(i)].n_inducing);
    }
    out->view.max_inducing = max_inducing;
    return HGP_OK;
  }

#undef HGP_SIZE_ROW
#undef HGP_BIND_ROW
#undef HGP_READ_SECTION

  const uint8_t* bytes_;
  size_t size_;
  std::string* error_;
  uint32_t section_count_ = 0;
  uint64_t file_size_ = 0;  // 0: the file is the size_ bytes at bytes_
  bool checksums_known_ = false;
  uint32_t file_crc_ = 0;
  std::vector<SectionEntry> entries_;
  struct Found {
    const SectionEntry* entry = nullptr;
    int count = 0;
  };
  std::vector<Found> lookup_[layout::kTransitions - layout::kMetadata + 1];  // [kind][index]
  int32_t n_x_ = 0, n_u_ = 0;
};

void write_error(const std::string& message, char* error, size_t capacity) {
  if (!error || capacity == 0) return;
  std::snprintf(error, capacity, "%s", message.c_str());
}

// The guard's fast-path tables, every GP's arrays for gp_linearise, then the arrays of every shared-kernel GP, in
// one allocation owned by the handle; false when it cannot be made. A shared-kernel GP
// whose arrays cannot be derived (a singular factor) keeps the per-output path, which
// computes the same prediction.
bool attach_derived_arrays(hgp_model* handle, GpView* views, size_t count) {
  SvmView& guard = handle->view.guard;
  const bool guard_tables = guard.n_class > 1 && guard.n_sv > 0;
  size_t total = guard_tables ? align_up(int64_t(guard_fast_tables_doubles(guard) * sizeof(double))) : 0;
  for (size_t g = 0; g < count; ++g) {
    total += align_up(int64_t(linearise_arrays_doubles(views[g]) * sizeof(double)));
    if (has_shared_kernel(views[g])) total += align_up(int64_t(shared_kernel_doubles(views[g]) * sizeof(double)));
  }
  if (total == 0) return true;
  handle->derived = static_cast<double*>(std::aligned_alloc(size_t(layout::kAlignment), total));
  if (!handle->derived) return false;
  auto* next = reinterpret_cast<uint8_t*>(handle->derived);
  if (guard_tables) {
    guard_fast_tables(guard, guard.support_vectors, 1, guard.n_sv, reinterpret_cast<double*>(next),
                      &guard.fast_tables);
    next += align_up(int64_t(guard_fast_tables_doubles(guard) * sizeof(double)));
  }
  for (size_t g = 0; g < count; ++g) {
    derive_linearise_arrays(&views[g], reinterpret_cast<double*>(next));
    next += align_up(int64_t(linearise_arrays_doubles(views[g]) * sizeof(double)));
    if (has_shared_kernel(views[g])) {
      derive_shared_kernel(&views[g], reinterpret_cast<double*>(next));
      next += align_up(int64_t(shared_kernel_doubles(views[g]) * sizeof(double)));
    }
  }
  return true;
}

}  // namespace

hgp_status validate_model_bytes(const uint8_t* bytes, size_t size, std::string* error) {
  Parsed parsed;
  return Parser(bytes, size, error).parse(&parsed);
}

}  // namespace hgp

extern "C" hgp_status hgp_model_load_memory(const void* bytes, size_t size, hgp_model** model, char* error,
                                            size_t error_capacity) {
  using namespace hgp;
  if (!model) {
    write_error("no output handle", error, error_capacity);
    return HGP_ERR_NULL_ARGUMENT;
  }
  *model = nullptr;
  if (!bytes && size != 0) {
    write_error("no model bytes", error, error_capacity);
    return HGP_ERR_NULL_ARGUMENT;
  }
  std::string message;
  Parsed probe;
  // Validate in place first: nothing is allocated for a file that will be refused.
  hgp_status status = Parser(static_cast<const uint8_t*>(bytes), size, &message).parse(&probe);
  if (status != HGP_OK) {
    write_error(message, error, error_capacity);
    return status;
  }
  // One allocation: the file bytes (64-byte aligned), then the GP views, then derived tables.
  const size_t file_part = size_t(align_up(int64_t(size)));
  const size_t views_part = size_t(align_up(int64_t(probe.gp_views.size() * sizeof(GpView))));
  const size_t sv_part = size_t(align_up(int64_t(probe.sv_start.size() * sizeof(int32_t))));
  const size_t index_part = size_t(align_up(int64_t(probe.transition_index.size() * sizeof(int32_t))));
  const size_t total = file_part + views_part + sv_part + index_part;
  auto* handle = new (std::nothrow) hgp_model();
  void* storage = handle ? std::aligned_alloc(size_t(layout::kAlignment), total) : nullptr;
  if (!storage) {
    delete handle;
    write_error("out of memory loading a model of " + std::to_string(size) + " bytes", error, error_capacity);
    return HGP_ERR_OUT_OF_MEMORY;
  }
  auto* base = static_cast<uint8_t*>(storage);
  std::memset(base, 0, total);
  std::memcpy(base, bytes, size);
  Parsed parsed;  // bind again, now into the owned copy
  Parser bind(base, size, &message);
  bind.trust_checksums(probe.file_crc);
  status = bind.parse(&parsed);
  if (status != HGP_OK) {  // cannot happen: same bytes
    std::free(storage);
    delete handle;
    write_error(message, error, error_capacity);
    return status;
  }
  auto* views = reinterpret_cast<GpView*>(base + file_part);
  std::copy(parsed.gp_views.begin(), parsed.gp_views.end(), views);
  auto* sv_start = reinterpret_cast<int32_t*>(base + file_part + views_part);
  std::copy(parsed.sv_start.begin(), parsed.sv_start.end(), sv_start);
  auto* transition_index = reinterpret_cast<int32_t*>(base + file_part + views_part + sv_part);
  std::copy(parsed.transition_index.begin(), parsed.transition_index.end(), transition_index);
  handle->view = parsed.view;
  handle->view.mode_gp = views;
  handle->view.reset_gp = views + parsed.view.n_modes;
  handle->view.guard.sv_start = sv_start;
  handle->view.transition_index = transition_index;
  handle->storage = storage;
  handle->storage_bytes = total;
  if (!attach_derived_arrays(handle, views, probe.gp_views.size())) {
    hgp_model_free(handle);
    write_error("out of memory deriving the GPs' arrays of a model of " + std::to_string(size) + " bytes",
                error, error_capacity);
    return HGP_ERR_OUT_OF_MEMORY;
  }
  *model = handle;
  return HGP_OK;
}

extern "C" hgp_status hgp_model_load_file(const char* path, hgp_model** model, char* error, size_t error_capacity) {
  using namespace hgp;
  if (model) *model = nullptr;
  if (!path || !model) {
    write_error("no path or output handle", error, error_capacity);
    return HGP_ERR_NULL_ARGUMENT;
  }
  // Not blocking on a FIFO, only a regular file, the size capped; then the header against
  // the file's size, all before the rest is read or anything is allocated for it.
  std::string message;
  InputFile file;
  if (!file.open(path, layout::kMaxFileBytes, &message)) {
    write_error(message, error, error_capacity);
    return HGP_ERR_IO;
  }
  uint8_t header[layout::kHeaderBytes] = {0};
  const size_t header_bytes = size_t(std::min<uint64_t>(file.size(), sizeof(header)));
  if (!file.read(header, header_bytes, &message)) {
    write_error(message, error, error_capacity);
    return HGP_ERR_IO;
  }
  hgp_status status = Parser(header, header_bytes, &message).check_header(file.size());
  if (status != HGP_OK) {
    write_error(std::string(path) + ": " + message, error, error_capacity);
    return status;
  }
  std::vector<uint8_t> bytes(size_t(file.size()));
  std::memcpy(bytes.data(), header, header_bytes);
  if (!file.read(bytes.data() + header_bytes, bytes.size() - header_bytes, &message) || !file.at_end(&message)) {
    write_error(message, error, error_capacity);
    return HGP_ERR_IO;
  }
  char inner[512] = {0};
  status = hgp_model_load_memory(bytes.data(), bytes.size(), model, inner, sizeof(inner));
  if (status != HGP_OK) write_error(std::string(path) + ": " + inner, error, error_capacity);
  return status;
}

extern "C" void hgp_model_free(hgp_model* model) {
  if (!model) return;
  std::free(model->storage);
  std::free(model->derived);
  delete model;
}

extern "C" hgp_status hgp_model_get_info(const hgp_model* model, hgp_model_info* info) {
  if (!model || !info) return HGP_ERR_NULL_ARGUMENT;
  const hgp::ModelView& v = model->view;
  std::memset(info, 0, sizeof(*info));
  info->n_x = v.n_x;
  info->n_u = v.n_u;
  info->n_modes = v.n_modes;
  info->n_transitions = v.n_transitions;
  info->max_inducing = v.max_inducing;
  info->guard_support_vectors = v.guard.n_sv;
  info->guard_classes = v.guard.n_class;
  info->checksum = v.checksum;
  info->file_bytes = v.file_bytes;
  std::snprintf(info->name, sizeof(info->name), "%s", v.name);
  return HGP_OK;
}

extern "C" hgp_status hgp_model_initial_probability(const hgp_model* model, int32_t mode,
                                                    double* probability) {
  if (!model || !probability) return HGP_ERR_NULL_ARGUMENT;
  if (mode < 0 || mode >= model->view.n_modes) return HGP_ERR_BAD_REQUEST;
  *probability = model->view.initial_mode_prob[mode];
  return HGP_OK;
}

extern "C" hgp_status hgp_model_operating_point(const hgp_model* model, int32_t mode,
                                                double* xu_mean, double* xu_var) {
  if (!model || !xu_mean || !xu_var) return HGP_ERR_NULL_ARGUMENT;
  const hgp::ModelView& v = model->view;
  if (mode < 0 || mode >= v.n_modes) return HGP_ERR_BAD_REQUEST;
  const hgp::GpView& gp = v.mode_gp[mode];
  const int n_in = gp.n_in, m = gp.n_inducing;  // output 0's inducing points
  for (int i = 0; i < n_in; ++i) {
    double sum = 0;
    for (int j = 0; j < m; ++j) sum += gp.inducing[size_t(j) * n_in + i];
    const double mean = m > 0 ? sum / m : 0.0;
    double squares = 0;
    for (int j = 0; j < m; ++j) {
      const double d = gp.inducing[size_t(j) * n_in + i] - mean;
      squares += d * d;
    }
    xu_mean[i] = mean;
    xu_var[i] = m > 1 ? squares / (m - 1) : 0.0;
  }
  return HGP_OK;
}

extern "C" hgp_status hgp_model_transition(const hgp_model* model, int32_t index, int32_t* from, int32_t* to,
                                           int32_t* count) {
  if (!model || !from || !to || !count) return HGP_ERR_NULL_ARGUMENT;
  if (index < 0 || index >= model->view.n_transitions) return HGP_ERR_BAD_REQUEST;
  *from = model->view.transition_from[index];
  *to = model->view.transition_to[index];
  *count = model->view.transition_count[index];
  return HGP_OK;
}
