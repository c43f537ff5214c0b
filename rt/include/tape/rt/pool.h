// ObjectPool<T, N>: N slots of T with O(1) allocate/free through an index free list, and the
// capacity / in-use / peak / failure statistics that libcanard's allocator reports. allocate() on
// an exhausted pool returns nullptr and counts a failure; free() of a pointer the pool does not own,
// or of a slot already free, is refused (returns false) and counted, never corrupts the list.
//
// Time: O(1) for allocate, free and stats. Memory: N * (sizeof(T) + 5) bytes inline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>

namespace tape::rt {

struct PoolStats {
  std::size_t capacity = 0;
  std::size_t in_use = 0;
  std::size_t peak = 0;
  std::uint64_t failures = 0;   // allocate() on an empty pool
  std::uint64_t bad_frees = 0;  // free() of a foreign pointer or of a free slot
};

template <typename T, std::size_t N>
class ObjectPool {
  static_assert(N > 0 && N < UINT32_MAX);

 public:
  ObjectPool() {
    for (std::uint32_t i = 0; i < N; ++i) next_[i] = i + 1;
    free_head_ = 0;
  }
  ObjectPool(const ObjectPool&) = delete;
  ObjectPool& operator=(const ObjectPool&) = delete;
  ~ObjectPool() {
    for (std::uint32_t i = 0; i < N; ++i)
      if (used_[i]) slot(i)->~T();
  }

  template <typename... A>
  T* allocate(A&&... a) {
    if (free_head_ == kNone) {
      ++stats_.failures;
      return nullptr;
    }
    const std::uint32_t i = free_head_;
    free_head_ = next_[i];
    used_[i] = true;
    if (++stats_.in_use > stats_.peak) stats_.peak = stats_.in_use;
    return ::new (static_cast<void*>(slot(i))) T(std::forward<A>(a)...);
  }

  bool free(T* p) {
    const std::uint32_t i = index_of(p);
    if (i == kNone || !used_[i]) {
      ++stats_.bad_frees;
      return false;
    }
    p->~T();
    used_[i] = false;
    next_[i] = free_head_;
    free_head_ = i;
    --stats_.in_use;
    return true;
  }

  bool owns(const T* p) const { return index_of(p) != kNone; }
  static constexpr std::size_t capacity() { return N; }
  std::size_t in_use() const { return stats_.in_use; }
  PoolStats stats() const {
    PoolStats s = stats_;
    s.capacity = N;
    return s;
  }

 private:
  static constexpr std::uint32_t kNone = static_cast<std::uint32_t>(N);
  T* slot(std::uint32_t i) {
    return std::launder(static_cast<T*>(static_cast<void*>(storage_ + i * sizeof(T))));
  }
  std::uint32_t index_of(const T* p) const {
    const auto* b = reinterpret_cast<const unsigned char*>(p);
    if (b < storage_ || b >= storage_ + sizeof(storage_)) return kNone;
    const std::size_t off = static_cast<std::size_t>(b - storage_);
    if (off % sizeof(T) != 0) return kNone;
    return static_cast<std::uint32_t>(off / sizeof(T));
  }

  alignas(T) unsigned char storage_[N * sizeof(T)];
  std::uint32_t next_[N];
  bool used_[N]{};
  std::uint32_t free_head_;
  PoolStats stats_{};
};

}  // namespace tape::rt
