// status.cpp - the message table of hgp_status, and the build description.
#include <cstdio>

#include "hgp/hgp.h"
#include "kernel_table.hpp"

namespace {
// Parallel to hgp_status; the static_assert keeps the two from drifting apart.
const char* const kStatusMessages[] = {
    "ok",
    "a required argument was NULL",
    "the model file could not be opened or read",
    "not an hgp model file (bad magic)",
    "unsupported model format version",
    "model written with the other byte order",
    "model scalar size is not 8 bytes",
    "model file is truncated",
    "model section checksum mismatch",
    "model layout is inconsistent (sizes, offsets or references)",
    "model holds a NaN, Inf or out-of-range value",
    "out of memory",
    "workspace limits are non-positive or too large",
    "workspace memory is smaller than hgp_workspace_size",
    "workspace memory is not 64-byte aligned",
    "bad request (NaN/Inf, non-PSD covariance or bad policy)",
    "request exceeds the workspace limits",
    "workspace or result was made for another model",
    "numerical failure after jitter escalation",
    "deadline reached before the horizon",
};
static_assert(sizeof(kStatusMessages) / sizeof(kStatusMessages[0]) == HGP_STATUS_COUNT,
              "one message per hgp_status");
}  // namespace

extern "C" const char* hgp_status_message(hgp_status status) {
  if (status < 0 || status >= HGP_STATUS_COUNT) return "unknown status";
  return kStatusMessages[status];
}

extern "C" const char* hgp_build_info(void) {
  static const char* const text = [] {
    static char buffer[256];
    std::snprintf(buffer, sizeof(buffer), "%s kernels=%s", HGP_BUILD_DESCRIPTION,
                  hgp::kernel_path_description());
    return buffer;
  }();
  return text;
}

extern "C" uint32_t hgp_api_version(void) { return HGP_API_VERSION; }
