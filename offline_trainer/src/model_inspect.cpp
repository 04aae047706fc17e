// model_inspect.cpp - see model_inspect.hpp.
#include "model_inspect.hpp"

#include <cstdio>
#include <sstream>

#include "byte_order.hpp"
#include "hgp/hgp.h"
#include "hgp/model_limits.h"
#include "input_file.hpp"
#include "model_internal.hpp"
#include "model_layout.hpp"
#include "printable_text.hpp"
#include "shared_kernel.hpp"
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

std::string gp_size(const GpView& g, int32_t points) {
  char text[128];
  std::snprintf(text, sizeof(text), "%d inducing (%s%s), %.1f KiB", g.n_inducing,
                g.n_inducing == points ? "exact" : "sparse", has_shared_kernel(g) ? ", shared kernel" : "",
                8.0 * (2.0 * g.n_inducing * g.n_inducing + g.n_inducing * (g.n_in + 1.0)) * g.n_out / 1024);
  return text;
}

// Names joined by '\n' as a comma-separated list, safe to print.
std::string name_list(const char* joined) {
  std::string names = joined;
  for (char& c : names)
    if (c == '\n') c = ',';
  return printable_text(names, 400);
}

// The part of the provenance `hgp-train fit --select` wrote (model_selection.hpp's
// selection_provenance), one candidate a line; empty without it.
std::string selection_lines(const std::string& provenance) {
  const size_t at = provenance.find("; selection: ");
  if (at == std::string::npos) return "";
  std::string part = provenance.substr(at + 13);
  std::string chosen;
  const size_t chosen_at = part.find("; chosen ");
  if (chosen_at != std::string::npos) {
    chosen = part.substr(chosen_at + 2);
    part.resize(chosen_at);
  }
  const size_t list_at = part.find(':');
  std::ostringstream out;
  out << "selection (fit --select): " << printable_text(part.substr(0, list_at), 200) << "\n";
  if (list_at != std::string::npos) {
    std::istringstream items(part.substr(list_at + 1));
    std::string item;
    while (std::getline(items, item, ','))
      if (item.find_first_not_of(' ') != std::string::npos)
        out << "  " << printable_text(item.substr(item.find_first_not_of(' ')), 100) << "\n";
  }
  if (!chosen.empty()) out << "  " << printable_text(chosen, 100) << "\n";
  return out.str();
}

}  // namespace

bool inspect_model_file(const std::string& path, std::string* text, std::string* error) {
  // Read once: the section table below comes from the very bytes that were validated.
  std::string bytes;
  if (!read_input_file(path, HGP_MAX_MODEL_BYTES, &bytes, error)) return false;
  hgp_model* model = nullptr;
  char message[512] = {0};
  if (hgp_model_load_memory(bytes.data(), bytes.size(), &model, message, sizeof(message)) != HGP_OK) {
    *error = path + ": " + message;
    return false;
  }
  const ModelView& v = model->view;
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "model %s: %s, %llu bytes, CRC32 %08x, format v%u\n",
                printable_text(path, 200).c_str(), printable_text(v.name).c_str(),
                static_cast<unsigned long long>(v.file_bytes), v.checksum, HGP_FORMAT_VERSION);
  out << line;
  out << "state n_x " << v.n_x << " (" << name_list(v.state_names) << "), action n_u " << v.n_u << " ("
      << name_list(v.action_names) << ")\n";
  out << "provenance: " << printable_text(v.provenance, 2000) << "\n";
  out << selection_lines(v.provenance);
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
  const auto* file = reinterpret_cast<const uint8_t*>(bytes.data());
  const uint32_t sections = load_le<uint32_t>(file + 20);
  out << "sections:\n";
  for (uint32_t s = 0; s < sections; ++s) {
    const uint8_t* e = file + layout::kHeaderBytes + s * layout::kSectionEntryBytes;
    std::snprintf(line, sizeof(line), "  %-11s %3u  offset %10llu  %10llu bytes  CRC32 %08x\n", kind_name(load_le<uint32_t>(e)),
                  load_le<uint32_t>(e + 4), static_cast<unsigned long long>(load_le<uint64_t>(e + 8)),
                  static_cast<unsigned long long>(load_le<uint64_t>(e + 16)), load_le<uint32_t>(e + 24));
    out << line;
  }
  *text = out.str();
  return true;
}

}  // namespace hgp
