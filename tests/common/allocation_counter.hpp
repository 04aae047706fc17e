// allocation_counter.hpp - the tests' proof that a hot path allocates nothing: counts heap
// allocations while a CountAllocations lives. operator new (every form) is replaced in the
// test executable and always counted; malloc, calloc, realloc, aligned_alloc and
// posix_memalign are interposed and counted too, except under a sanitizer (which owns
// malloc): then counts_c_allocations() is false.
#pragma once

namespace hgp_test {

bool counts_c_allocations();

class CountAllocations {
 public:
  enum class Scope { kThisThread, kAllThreads };
  explicit CountAllocations(Scope scope = Scope::kThisThread);
  ~CountAllocations();
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const;

 private:
  Scope scope_;
};

}  // namespace hgp_test
