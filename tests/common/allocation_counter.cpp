#include "allocation_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// The replaced operator delete frees what the replaced operator new got from malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
thread_local bool t_counting = false;
std::atomic<bool> g_counting_all{false};
std::atomic<long> g_allocations{0};

inline void count_allocation() {
  if (t_counting || g_counting_all.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HGP_TEST_COUNTS_C 0
inline void* raw_malloc(size_t size) { return std::malloc(size); }
#else
#define HGP_TEST_COUNTS_C 1
// glibc's internal entry points: the wrappers below count every C allocation.
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* pointer, size_t size);
void* __libc_memalign(size_t alignment, size_t size);

void* malloc(size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  count_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, size_t size) {
  count_allocation();
  return __libc_realloc(pointer, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  count_allocation();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
}
// operator new counts once, not again in malloc.
inline void* raw_malloc(size_t size) { return __libc_malloc(size); }
#endif

namespace {
void* counted_new(size_t size) {
  count_allocation();
  if (void* p = raw_malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* counted_new(size_t size, std::align_val_t alignment) {
  count_allocation();
  const size_t a = size_t(alignment);
  void* p = nullptr;
#if HGP_TEST_COUNTS_C
  p = __libc_memalign(a, size ? size : 1);
#else
  if (posix_memalign(&p, a, size ? size : 1) != 0) p = nullptr;
#endif
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(size_t size) { return counted_new(size); }
void* operator new[](size_t size) { return counted_new(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept {
  count_allocation();
  return raw_malloc(size ? size : 1);
}
void* operator new[](size_t size, const std::nothrow_t&) noexcept {
  count_allocation();
  return raw_malloc(size ? size : 1);
}
void* operator new(size_t size, std::align_val_t a) { return counted_new(size, a); }
void* operator new[](size_t size, std::align_val_t a) { return counted_new(size, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { std::free(p); }

namespace hgp_test {

bool counts_c_allocations() { return HGP_TEST_COUNTS_C != 0; }

CountAllocations::CountAllocations(Scope scope) : scope_(scope) {
  g_allocations = 0;
  if (scope_ == Scope::kAllThreads) g_counting_all = true;
  else t_counting = true;
}
CountAllocations::~CountAllocations() {
  if (scope_ == Scope::kAllThreads) g_counting_all = false;
  else t_counting = false;
}
long CountAllocations::count() const { return g_allocations.load(); }

}  // namespace hgp_test
