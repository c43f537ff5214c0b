// Fixed-capacity vectors: FixedVector<T, N> keeps its N slots inline (capacity in the type, as in
// ETL's etl::vector); BoundedVector<T> takes its slots from a MemoryPlan block at init (capacity in
// the limits). Neither ever allocates. A push on a full vector is refused (returns false) and
// counted in overflows(), so callers degrade in a defined way instead of growing.
//
// Time: every operation O(1) except erase_at/insert_at (O(size)) and clear on non-trivial T.
// Memory: FixedVector: N * sizeof(T) + 8 bytes inline. BoundedVector: capacity * sizeof(T) in the
// caller's block + 24 bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <span>
#include <type_traits>
#include <utility>

#include "tape/rt/assert.h"

namespace tape::rt {

template <typename T, std::size_t N>
class FixedVector {
  static_assert(N > 0, "FixedVector needs a capacity");

 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  FixedVector() = default;
  FixedVector(const FixedVector& o) { copy_from(o); }
  FixedVector& operator=(const FixedVector& o) {
    if (this != &o) {
      clear();
      copy_from(o);
    }
    return *this;
  }
  ~FixedVector() { clear(); }

  static constexpr std::size_t capacity() { return N; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }
  // Pushes refused because the vector was full, since construction or reset_overflows().
  std::uint32_t overflows() const { return overflows_; }
  void reset_overflows() { overflows_ = 0; }

  T* data() { return ptr(0); }
  const T* data() const { return ptr(0); }
  T* begin() { return ptr(0); }
  T* end() { return ptr(size_); }
  const T* begin() const { return ptr(0); }
  const T* end() const { return ptr(size_); }
  std::span<T> span() { return {data(), size_}; }
  std::span<const T> span() const { return {data(), size_}; }

  T& operator[](std::size_t i) {
    TAPE_DASSERT(i < size_);
    return *ptr(i);
  }
  const T& operator[](std::size_t i) const {
    TAPE_DASSERT(i < size_);
    return *ptr(i);
  }
  T& front() { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }

  bool push_back(const T& v) { return emplace_back(v) != nullptr; }
  // Constructs in place; nullptr (and one overflow counted) when full.
  template <typename... A>
  T* emplace_back(A&&... a) {
    if (size_ == N) {
      ++overflows_;
      return nullptr;
    }
    T* p = ::new (static_cast<void*>(ptr(size_))) T(std::forward<A>(a)...);
    ++size_;
    return p;
  }
  void pop_back() {
    TAPE_DASSERT(size_ > 0);
    --size_;
    ptr(size_)->~T();
  }
  void clear() {
    if constexpr (!std::is_trivially_destructible_v<T>) {
      for (std::size_t i = 0; i < size_; ++i) ptr(i)->~T();
    }
    size_ = 0;
  }
  // Shrinks, or grows with value-initialised elements up to the capacity; false if n > N.
  bool resize(std::size_t n) {
    if (n > N) {
      ++overflows_;
      return false;
    }
    while (size_ > n) pop_back();
    while (size_ < n) emplace_back();
    return true;
  }
  // O(1) removal that does not keep the order: the last element moves into slot i.
  void swap_remove(std::size_t i) {
    TAPE_DASSERT(i < size_);
    if (i != size_ - 1) *ptr(i) = std::move(*ptr(size_ - 1));
    pop_back();
  }
  // Order-preserving removal, O(size).
  void erase_at(std::size_t i) {
    TAPE_DASSERT(i < size_);
    for (std::size_t k = i; k + 1 < size_; ++k) *ptr(k) = std::move(*ptr(k + 1));
    pop_back();
  }
  // Order-preserving insertion before slot i, O(size); false when full.
  bool insert_at(std::size_t i, const T& v) {
    TAPE_DASSERT(i <= size_);
    if (!emplace_back(v)) return false;
    for (std::size_t k = size_ - 1; k > i; --k) std::swap(*ptr(k), *ptr(k - 1));
    return true;
  }

 private:
  T* ptr(std::size_t i) { return std::launder(static_cast<T*>(static_cast<void*>(storage_))) + i; }
  const T* ptr(std::size_t i) const {
    return std::launder(static_cast<const T*>(static_cast<const void*>(storage_))) + i;
  }
  void copy_from(const FixedVector& o) {
    for (const T& v : o) emplace_back(v);
    overflows_ = o.overflows_;
  }

  alignas(T) unsigned char storage_[N * sizeof(T)];
  std::uint32_t size_ = 0;
  std::uint32_t overflows_ = 0;
};

// A vector of plain values (trivially destructible, copy-assignable: numbers, PODs, Eigen
// fixed-size vectors) whose storage is handed in once (from a MemoryPlan carve).
template <typename T>
class BoundedVector {
  static_assert(std::is_trivially_destructible_v<T> && std::is_copy_assignable_v<T>,
                "BoundedVector holds plain values");

 public:
  using value_type = T;
  BoundedVector() = default;
  BoundedVector(const BoundedVector&) = delete;
  BoundedVector& operator=(const BoundedVector&) = delete;

  // Binds the storage; the vector starts empty. O(1).
  void init(T* storage, std::size_t capacity) {
    data_ = storage;
    cap_ = capacity;
    size_ = 0;
    overflows_ = 0;
  }
  std::size_t capacity() const { return cap_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == cap_; }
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
  T& operator[](std::size_t i) {
    TAPE_DASSERT(i < size_);
    return data_[i];
  }
  const T& operator[](std::size_t i) const {
    TAPE_DASSERT(i < size_);
    return data_[i];
  }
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
  bool resize(std::size_t n) {
    if (n > cap_) {
      ++overflows_;
      return false;
    }
    for (std::size_t i = size_; i < n; ++i) data_[i] = T{};
    size_ = n;
    return true;
  }
  void swap_remove(std::size_t i) {
    TAPE_DASSERT(i < size_);
    data_[i] = data_[size_ - 1];
    --size_;
  }
  // Replaces the contents with a copy of src (truncated, and one overflow counted, if too long).
  void assign(std::span<const T> src) {
    std::size_t n = src.size();
    if (n > cap_) {
      ++overflows_;
      n = cap_;
    }
    for (std::size_t i = 0; i < n; ++i) data_[i] = src[i];  // src may not alias this vector
    size_ = n;
  }

 private:
  T* data_ = nullptr;
  std::size_t cap_ = 0;
  std::size_t size_ = 0;
  std::uint32_t overflows_ = 0;
};

}  // namespace tape::rt
