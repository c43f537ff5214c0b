// ScratchArena: a per-cycle bump allocator over a block from the memory plan. A cycle takes its
// temporary arrays from it and the cycle's end resets it; nothing is freed one by one. An
// allocation that does not fit returns nullptr and counts a failure; high_water() tells how much a
// cycle needed, so the limits can be tuned from flight logs.
//
// Time: O(1) per allocation and reset. Memory: the bytes handed to init(); 40 bytes of state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace tape::rt {

class ScratchArena {
 public:
  void init(void* mem, std::size_t bytes) {
    base_ = static_cast<unsigned char*>(mem);
    cap_ = bytes;
    used_ = 0;
  }
  // Raw bytes aligned to `align` (a power of two); nullptr when it does not fit.
  void* allocate(std::size_t bytes, std::size_t align = alignof(std::max_align_t)) {
    const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(base_) + used_;
    const std::uintptr_t a = (p + (align - 1)) & ~static_cast<std::uintptr_t>(align - 1);
    const std::size_t start = used_ + static_cast<std::size_t>(a - p);
    if (base_ == nullptr || start > cap_ || bytes > cap_ - start) {
      ++failures_;
      return nullptr;
    }
    used_ = start + bytes;
    if (used_ > high_water_) high_water_ = used_;
    return base_ + start;
  }
  // n value-initialised elements of a plain type.
  template <typename T>
  T* allocate_array(std::size_t n) {
    static_assert(std::is_trivially_destructible_v<T>, "the arena never runs destructors");
    void* p = allocate(n * sizeof(T), alignof(T));
    if (!p) return nullptr;
    T* t = static_cast<T*>(p);
    for (std::size_t i = 0; i < n; ++i) ::new (static_cast<void*>(t + i)) T();
    return t;
  }

  struct Mark {
    std::size_t used;
  };
  Mark mark() const { return {used_}; }
  void rewind(Mark m) { used_ = m.used; }
  void reset() { used_ = 0; }

  std::size_t capacity() const { return cap_; }
  std::size_t used() const { return used_; }
  std::size_t high_water() const { return high_water_; }
  std::uint64_t failures() const { return failures_; }

 private:
  unsigned char* base_ = nullptr;
  std::size_t cap_ = 0;
  std::size_t used_ = 0;
  std::size_t high_water_ = 0;
  std::uint64_t failures_ = 0;
};

// Rewinds the arena to where it was on construction: nested scratch within a cycle.
class ArenaScope {
 public:
  explicit ArenaScope(ScratchArena& a) : arena_(a), mark_(a.mark()) {}
  ~ArenaScope() { arena_.rewind(mark_); }
  ArenaScope(const ArenaScope&) = delete;
  ArenaScope& operator=(const ArenaScope&) = delete;

 private:
  ScratchArena& arena_;
  ScratchArena::Mark mark_;
};

}  // namespace tape::rt
