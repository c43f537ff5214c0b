// Binary min-heaps with fixed capacity, for A*, Dijkstra and best-first searches.
//  - BinaryHeap<T, Less>: storage handed in at init (from the memory plan). push() on a full heap
//    returns false and counts an overflow; the search then stops in its defined way.
//  - FixedBinaryHeap<T, N, Less>: the same with N slots inline.
// `Less(a, b)` true means a comes out first. Ties come out in a deterministic order (the heap's
// sift order is a pure function of the push/pop sequence).
//
// Time: push and pop O(log n), top O(1). Memory: capacity * sizeof(T).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <type_traits>
#include <utility>

#include "tape/rt/assert.h"

namespace tape::rt {

template <typename T, typename Less = std::less<T>>
class BinaryHeap {
  static_assert(std::is_trivially_copyable_v<T>, "BinaryHeap holds plain data");

 public:
  BinaryHeap() = default;
  explicit BinaryHeap(Less less) : less_(less) {}
  void init(T* storage, std::size_t capacity) {
    data_ = storage;
    cap_ = capacity;
    size_ = 0;
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return cap_; }
  std::uint32_t overflows() const { return overflows_; }
  void clear() { size_ = 0; }

  bool push(const T& v) {
    if (size_ == cap_) {
      ++overflows_;
      return false;
    }
    std::size_t i = size_++;
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!less_(v, data_[parent])) break;
      data_[i] = data_[parent];
      i = parent;
    }
    data_[i] = v;
    return true;
  }
  const T& top() const {
    TAPE_DASSERT(size_ > 0);
    return data_[0];
  }
  T pop() {
    TAPE_DASSERT(size_ > 0);
    T out = data_[0];
    const T last = data_[--size_];
    std::size_t i = 0;
    for (;;) {
      std::size_t c = 2 * i + 1;
      if (c >= size_) break;
      if (c + 1 < size_ && less_(data_[c + 1], data_[c])) ++c;
      if (!less_(data_[c], last)) break;
      data_[i] = data_[c];
      i = c;
    }
    if (size_ > 0) data_[i] = last;
    return out;
  }

 private:
  T* data_ = nullptr;
  std::size_t cap_ = 0;
  std::size_t size_ = 0;
  std::uint32_t overflows_ = 0;
  [[no_unique_address]] Less less_{};
};

template <typename T, std::size_t N, typename Less = std::less<T>>
class FixedBinaryHeap : public BinaryHeap<T, Less> {
 public:
  FixedBinaryHeap() { this->init(storage_, N); }
  explicit FixedBinaryHeap(Less less) : BinaryHeap<T, Less>(less) { this->init(storage_, N); }
  FixedBinaryHeap(const FixedBinaryHeap&) = delete;
  FixedBinaryHeap& operator=(const FixedBinaryHeap&) = delete;

 private:
  T storage_[N];
};

}  // namespace tape::rt
