// arena.hpp - 64-byte-aligned bump allocation inside caller memory.
//
// The workspace is one block of caller memory; hgp_workspace_create carves its
// persistent arrays out of it once (one table of sizes, workspace.hpp) and leaves a scratch region that the
// numerical kernels push and pop during a call (ScratchArena). Nothing here ever calls
// the heap; a push that does not fit returns nullptr, and so does every later push until
// the scope is released (a sizing bug the caller reports).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hgp {

constexpr size_t kArenaAlignment = 64;

// Rounds n up to the next multiple of 64.
inline constexpr size_t align_up(size_t n) {
  return (n + kArenaAlignment - 1) & ~(kArenaAlignment - 1);
}

// Bytes of `count` values of T, rounded up to the alignment (the unit of every table row).
template <class T>
inline constexpr size_t aligned_bytes(size_t count) {
  return align_up(count * sizeof(T));
}

// Scratch with mark/release. high_water() is the peak of used bytes since the last
// reset_high_water(), reported to users as stats.workspace_high_water.
class ScratchArena {
 public:
  ScratchArena() = default;
  ScratchArena(void* base, size_t capacity)
      : base_(static_cast<uint8_t*>(base)), capacity_(capacity) {}

  template <class T>
  T* push(size_t count) {
    const size_t bytes = aligned_bytes<T>(count);
    if (bytes > capacity_ - used_) {
      // Every later push of the scope fails too (until release()), so a caller that
      // pushes several arrays may check only the last one.
      used_ = capacity_;
      return nullptr;
    }
    T* result = reinterpret_cast<T*>(base_ + used_);
    used_ += bytes;
    if (used_ > high_water_) high_water_ = used_;
    return result;
  }

  size_t mark() const { return used_; }
  void release(size_t mark) { used_ = mark <= used_ ? mark : used_; }
  size_t used() const { return used_; }
  size_t high_water() const { return high_water_; }
  size_t capacity() const { return capacity_; }
  void reset_high_water() { high_water_ = used_; }

 private:
  uint8_t* base_ = nullptr;
  size_t capacity_ = 0;
  size_t used_ = 0;
  size_t high_water_ = 0;
};

// Releases everything pushed after its construction when it goes out of scope.
class ScratchScope {
 public:
  explicit ScratchScope(ScratchArena& arena) : arena_(arena), mark_(arena.mark()) {}
  ~ScratchScope() { arena_.release(mark_); }
  ScratchScope(const ScratchScope&) = delete;
  ScratchScope& operator=(const ScratchScope&) = delete;

 private:
  ScratchArena& arena_;
  size_t mark_;
};

}  // namespace hgp
