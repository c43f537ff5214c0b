// SeqBuffer<T>: a bounded sequence over storage handed in once (a MemoryPlan carve or an inline
// array), for element types that rt::BoundedVector refuses because they are not trivially
// copyable (Eigen vectors are trivially destructible but have user-provided copies). Like the rt
// containers it never allocates: a push on a full buffer is refused (returns false) and counted.
//
// Path is the planner's point sequence: a SeqBuffer<Vec3>. InlineSeq<T, N> carries N slots inline
// (tests, small fixed uses).
//
// Time: O(1) per operation except erase_at / insert_at / assign (O(size)).
// Memory: capacity * sizeof(T) in the caller's storage + 32 bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "tape/planner/geometry.h"
#include "tape/rt/assert.h"

namespace tape::planner {

template <typename T>
class SeqBuffer {
  static_assert(std::is_trivially_destructible_v<T>, "SeqBuffer never runs destructors");

 public:
  SeqBuffer() = default;
  SeqBuffer(const SeqBuffer&) = delete;
  SeqBuffer& operator=(const SeqBuffer&) = delete;

  // Binds the storage; the sequence starts empty. O(1).
  void init(T* storage, std::size_t capacity) {
    data_ = storage;
    cap_ = storage ? capacity : 0;
    size_ = 0;
    overflows_ = 0;
  }
  bool bound() const { return data_ != nullptr; }
  std::size_t capacity() const { return cap_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == cap_; }
  // Pushes (and assigns) refused or truncated because the buffer was full.
  std::uint32_t overflows() const { return overflows_; }
  void reset_overflows() { overflows_ = 0; }

  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  std::span<T> span() { return {data_, size_}; }
  std::span<const T> span() const { return {data_, size_}; }
  operator std::span<const T>() const { return span(); }  // NOLINT: paths pass as spans

  T& operator[](std::size_t i) {
    TAPE_DASSERT(i < size_);
    return data_[i];
  }
  const T& operator[](std::size_t i) const {
    TAPE_DASSERT(i < size_);
    return data_[i];
  }
  T& front() { return data_[0]; }
  const T& front() const { return data_[0]; }
  T& back() { return data_[size_ - 1]; }
  const T& back() const { return data_[size_ - 1]; }

  bool push_back(const T& v) {
    if (size_ == cap_) {
      ++overflows_;
      return false;
    }
    data_[size_++] = v;
    return true;
  }
  void pop_back() {
    TAPE_DASSERT(size_ > 0);
    --size_;
  }
  void clear() { size_ = 0; }
  // Size n: shrinks, or grows keeping whatever the new slots hold (the caller fills them);
  // false (counted) if n > capacity.
  bool resize(std::size_t n) {
    if (n > cap_) {
      ++overflows_;
      return false;
    }
    size_ = n;
    return true;
  }
  // Keeps the first n elements (n <= size).
  void truncate(std::size_t n) {
    if (n < size_) size_ = n;
  }
  // Order-preserving removal, O(size).
  void erase_at(std::size_t i) {
    TAPE_DASSERT(i < size_);
    for (std::size_t k = i; k + 1 < size_; ++k) data_[k] = data_[k + 1];
    --size_;
  }
  // Order-preserving insertion before slot i, O(size); false (counted) when full.
  bool insert_at(std::size_t i, const T& v) {
    TAPE_DASSERT(i <= size_);
    if (size_ == cap_) {
      ++overflows_;
      return false;
    }
    for (std::size_t k = size_; k > i; --k) data_[k] = data_[k - 1];
    data_[i] = v;
    ++size_;
    return true;
  }
  // Replaces the contents with src; truncated (one overflow counted) if longer than the capacity.
  // src may not alias this buffer.
  bool assign(std::span<const T> src) {
    std::size_t n = src.size();
    bool ok = true;
    if (n > cap_) {
      ++overflows_;
      n = cap_;
      ok = false;
    }
    for (std::size_t i = 0; i < n; ++i) data_[i] = src[i];
    size_ = n;
    return ok;
  }

 private:
  T* data_ = nullptr;
  std::size_t cap_ = 0;
  std::size_t size_ = 0;
  std::uint32_t overflows_ = 0;
};

template <typename T, std::size_t N>
class InlineSeq : public SeqBuffer<T> {
 public:
  InlineSeq() { this->init(storage_, N); }

 private:
  T storage_[N];
};

using Path = SeqBuffer<Vec3>;
template <std::size_t N>
using InlinePath = InlineSeq<Vec3, N>;

}  // namespace tape::planner
