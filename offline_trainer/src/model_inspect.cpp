// model_inspect.cpp - see model_inspect.hpp.
#include "model_inspect.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "byte_order.hpp"
#include "hgp/hgp.h"
#include "model_internal.hpp"
#include "model_layout.hpp"
#include "transition_table.hpp"

namespace hgp {
namespace {

const char* kind_name(uint32_t kind) {
  switch (kind) {
    case layout::kMetadata: return "metadata";
    case layout::kModeGp: return "mode GP";
    case layout::kResetGp: return "reset GP";
    case layout::kGuard: return "guard";
    case layout::kTransitions: return "transitions";
    default: return "?";
  }
}

// The reset-map threshold the trainer recorded ("min_learned_samples N"), or the default.
int32_t recorded_min_learned_samples(const std::string& provenance) {
  const std::string key = "min_learned_samples ";
  const size_t at = provenance.find(key);
  if (at == std::string::npos) return TransitionTableOptions{}.min_learned_samples;
  return int32_t(std::atoi(provenance.c_str() + at + key.size()));
}

// Every output with output 0's lengthscales and inducing inputs, bit for bit (what
// hgp-train fit --shared-kernel writes).
bool shares_kernel(const GpView& g) {
  const size_t lengthscale_bytes = sizeof(double) * size_t(g.n_in);
  const size_t inducing_bytes = lengthscale_bytes * size_t(g.n_inducing);
  for (int32_t d = 1; d < g.n_out; ++d)
    if (std::memcmp(g.lengthscale, g.lengthscale + size_t(d) * g.n_in, lengthscale_bytes) != 0 ||
        std::memcmp(g.inducing, g.inducing + size_t(d) * g.n_in * g.n_inducing, inducing_bytes) != 0)
      return false;
  return g.n_out > 1;
}

std::string gp_size(const GpView& g, int32_t points) {
  char text[128];
  std::snprintf(text, sizeof(text), "%d inducing (%s%s), %.1f KiB", g.n_inducing,
                g.n_inducing == points ? "exact" : "sparse", shares_kernel(g) ? ", shared kernel" : "",
                8.0 * (2.0 * g.n_inducing * g.n_inducing + g.n_inducing * (g.n_in + 1.0)) * g.n_out / 1024);
  return text;
}

}  // namespace

bool inspect_model_file(const std::string& path, std::string* text, std::string* error) {
  hgp_model* model = nullptr;
  char message[512] = {0};
  if (hgp_model_load_file(path.c_str(), &model, message, sizeof(message)) != HGP_OK) {
    *error = message;
    return false;
  }
  const ModelView& v = model->view;
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "model %s: %s, %llu bytes, CRC32 %08x, format v%u\n", path.c_str(), v.name,
                static_cast<unsigned long long>(v.file_bytes), v.checksum, HGP_FORMAT_VERSION);
  out << line;
  std::snprintf(line, sizeof(line), "state n_x %d (%s), action n_u %d (%s)\n", v.n_x, v.state_names, v.n_u, v.action_names);
  std::string dims = line;
  for (char& c : dims)
    if (c == '\n') c = ',';
  dims.back() = '\n';
  out << dims;
  out << "provenance: " << v.provenance << "\n";
  out << v.n_modes << " modes:\n";
  for (int i = 0; i < v.n_modes; ++i) {
    std::snprintf(line, sizeof(line), "  mode %d: %d points, p(z0) %.3f, GP %s\n", i, v.mode_points[i],
                  v.initial_mode_prob[i], gp_size(v.mode_gp[i], v.mode_points[i]).c_str());
    out << line;
  }
  const TransitionTableOptions rule{recorded_min_learned_samples(v.provenance)};
  out << v.n_transitions << " transitions:\n";
  for (int t = 0; t < v.n_transitions; ++t) {
    std::snprintf(line, sizeof(line), "  %d -> %d: %d samples, reset map %s, GP %s\n", v.transition_from[t],
                  v.transition_to[t], v.transition_count[t], reset_fit_name(reset_fit_for_count(v.transition_count[t], rule)),
                  gp_size(v.reset_gp[t], v.transition_count[t]).c_str());
    out << line;
  }
  const SvmView& g = v.guard;
  out << "guard: libsvm C-SVC RBF, " << g.n_class << " classes (labels";
  for (int c = 0; c < g.n_class; ++c) out << " " << g.labels[c] << ":" << g.n_sv_per_class[c] << "sv";
  std::snprintf(line, sizeof(line), "), %d support vectors, gamma %.6g\n", g.n_sv, g.gamma);
  out << line;
  hgp_model_free(model);

  // Section checksums straight from the table (the loader has verified them).
  std::ifstream file(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const uint32_t sections = load_le<uint32_t>(bytes.data() + 20);
  out << "sections:\n";
  for (uint32_t s = 0; s < sections; ++s) {
    const uint8_t* e = bytes.data() + layout::kHeaderBytes + s * layout::kSectionEntryBytes;
    std::snprintf(line, sizeof(line), "  %-11s %3u  offset %10llu  %10llu bytes  CRC32 %08x\n", kind_name(load_le<uint32_t>(e)),
                  load_le<uint32_t>(e + 4), static_cast<unsigned long long>(load_le<uint64_t>(e + 8)),
                  static_cast<unsigned long long>(load_le<uint64_t>(e + 16)), load_le<uint32_t>(e + 24));
    out << line;
  }
  *text = out.str();
  return true;
}

}  // namespace hgp
