// kernel_table.cpp - which instruction-set path runs (kernel_table.hpp).
#include "kernel_table.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hgp {

#if defined(HGP_KERNEL_PATHS_X86)
namespace isa_sse2 { extern const KernelTable kTable; }
namespace isa_avx2 { extern const KernelTable kTable; }
namespace isa_avx512 { extern const KernelTable kTable; }
#else
namespace isa_scalar { extern const KernelTable kTable; }
#endif

namespace {

const char* const kPathNames[] = {"sse2", "avx2", "avx512", "scalar"};
static_assert(sizeof(kPathNames) / sizeof(kPathNames[0]) == size_t(KernelPath::kCount), "a name per path");

bool cpu_runs(KernelPath path) {
#if defined(HGP_KERNEL_PATHS_X86)
  // __builtin_cpu_supports also checks (XGETBV) that the OS saves the vector registers.
  __builtin_cpu_init();
  switch (path) {
    case KernelPath::kSse2: return true;  // the x86-64 baseline
    case KernelPath::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelPath::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") &&
             __builtin_cpu_supports("fma");
    default: return false;
  }
#else
  return path == KernelPath::kScalar;
#endif
}

const KernelTable* table_of(KernelPath path) {
#if defined(HGP_KERNEL_PATHS_X86)
  switch (path) {
    case KernelPath::kSse2: return &isa_sse2::kTable;
    case KernelPath::kAvx2: return &isa_avx2::kTable;
    case KernelPath::kAvx512: return &isa_avx512::kTable;
    default: return nullptr;
  }
#else
  return path == KernelPath::kScalar ? &isa_scalar::kTable : nullptr;
#endif
}

// The widest path the CPU runs, or the one HGP_ISA names if the CPU runs it.
const KernelTable* choose() {
  const KernelTable* best = nullptr;
  for (int p = 0; p < int(KernelPath::kCount); ++p)
    if (cpu_runs(KernelPath(p)) && table_of(KernelPath(p))) best = table_of(KernelPath(p));
  const char* wanted = std::getenv("HGP_ISA");
  if (wanted && *wanted)
    for (int p = 0; p < int(KernelPath::kCount); ++p)
      if (std::strcmp(wanted, kPathNames[p]) == 0 && cpu_runs(KernelPath(p)) && table_of(KernelPath(p)))
        best = table_of(KernelPath(p));
  return best;
}

}  // namespace

const KernelTable& active_kernels() {
  static const KernelTable* const chosen = choose();  // once per process, thread-safe
  return *chosen;
}

const KernelTable* kernels_for(KernelPath path) {
  return cpu_runs(path) ? table_of(path) : nullptr;
}

const char* kernel_path_description() {
  static const char* const text = [] {
    static char buffer[96];
    int used = std::snprintf(buffer, sizeof(buffer), "%s (cpu runs", active_kernels().path);
    for (int p = 0; p < int(KernelPath::kCount); ++p)
      if (kernels_for(KernelPath(p)))
        used += std::snprintf(buffer + used, sizeof(buffer) - size_t(used), " %s", kPathNames[p]);
    std::snprintf(buffer + used, sizeof(buffer) - size_t(used), ")");
    return buffer;
  }();
  return text;
}

}  // namespace hgp
