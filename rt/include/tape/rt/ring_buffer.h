// RingBuffer<T, N>: a single-thread circular buffer with inline storage. push() refuses when full
// (counted); push_overwrite() drops the oldest element instead (counted), which suits histories
// such as the flown trajectory's last N poses.
//
// Time: O(1) for every operation. Memory: N * sizeof(T) + 16 bytes inline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "tape/rt/assert.h"

namespace tape::rt {

template <typename T, std::size_t N>
class RingBuffer {
  static_assert(N > 0);
  static_assert(std::is_trivially_copyable_v<T>, "RingBuffer holds plain data");

 public:
  static constexpr std::size_t capacity() { return N; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }
  std::uint32_t overflows() const { return overflows_; }

  bool push(const T& v) {
    if (size_ == N) {
      ++overflows_;
      return false;
    }
    buf_[(head_ + size_) % N] = v;
    ++size_;
    return true;
  }
  void push_overwrite(const T& v) {
    if (size_ == N) {
      ++overflows_;
      head_ = (head_ + 1) % N;
      --size_;
    }
    push(v);
  }
  bool pop(T& out) {
    if (size_ == 0) return false;
    out = buf_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return true;
  }
  // i = 0 is the oldest element.
  const T& operator[](std::size_t i) const {
    TAPE_DASSERT(i < size_);
    return buf_[(head_ + i) % N];
  }
  T& operator[](std::size_t i) {
    TAPE_DASSERT(i < size_);
    return buf_[(head_ + i) % N];
  }
  const T& newest() const { return (*this)[size_ - 1]; }
  void clear() {
    head_ = 0;
    size_ = 0;
  }

 private:
  T buf_[N]{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint32_t overflows_ = 0;
};

}  // namespace tape::rt
