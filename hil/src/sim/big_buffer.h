// A fixed-size array of trivially copyable values for the simulator's large grids, in memory that
// asks the kernel for transparent huge pages (madvise MADV_HUGEPAGE). Why: on this kind of virtual
// machine a first touch of a 4 KiB page costs ~8 µs (measured: 100 MB memset 0.8 s with 4 KiB pages,
// 0.02 s with 2 MiB pages), so a 23 M-voxel world's byte grid alone would spend 0.2 s in page
// faults. Falls back to plain pages where huge pages are refused. Move-only.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>
#include <type_traits>
#include <utility>

namespace tape::hil {

template <typename T>
class BigBuffer {
  static_assert(std::is_trivially_copyable_v<T>, "BigBuffer holds plain values");

 public:
  BigBuffer() = default;
  explicit BigBuffer(std::size_t n) { allocate(n); }
  BigBuffer(std::size_t n, const T& fill) {
    allocate(n);
    assign_all(fill);
  }
  BigBuffer(const BigBuffer&) = delete;
  BigBuffer& operator=(const BigBuffer&) = delete;
  BigBuffer(BigBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  BigBuffer& operator=(BigBuffer&& o) noexcept {
    if (this != &o) {
      std::free(p_);
      p_ = std::exchange(o.p_, nullptr);
      n_ = std::exchange(o.n_, 0);
    }
    return *this;
  }
  ~BigBuffer() { std::free(p_); }

  // Resizes to n values, all `fill` (the old contents are dropped).
  void assign(std::size_t n, const T& fill) {
    if (n != n_) {
      std::free(p_);
      p_ = nullptr;
      n_ = 0;
      allocate(n);
    }
    assign_all(fill);
  }
  void assign_all(const T& fill) {
    if constexpr (sizeof(T) == 1) {
      std::memset(static_cast<void*>(p_), static_cast<int>(*reinterpret_cast<const unsigned char*>(&fill)), n_);
    } else {
      for (std::size_t i = 0; i < n_; ++i) p_[i] = fill;
    }
  }
  void reset() {
    std::free(p_);
    p_ = nullptr;
    n_ = 0;
  }

  T* data() { return p_; }
  const T* data() const { return p_; }
  std::size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  T& operator[](std::size_t i) { return p_[i]; }
  const T& operator[](std::size_t i) const { return p_[i]; }
  T* begin() { return p_; }
  T* end() { return p_ + n_; }
  const T* begin() const { return p_; }
  const T* end() const { return p_ + n_; }

 private:
  static constexpr std::size_t kHuge = std::size_t{2} << 20;
  void allocate(std::size_t n) {
    if (n == 0) return;
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= kHuge) {
      const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      p_ = static_cast<T*>(std::aligned_alloc(kHuge, rounded));
      if (p_) madvise(static_cast<void*>(p_), rounded, MADV_HUGEPAGE);
    } else {
      p_ = static_cast<T*>(std::malloc(bytes));
    }
    if (!p_) throw std::bad_alloc();
    n_ = n;
  }
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace tape::hil
