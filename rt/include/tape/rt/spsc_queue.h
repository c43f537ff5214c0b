// SpscQueue<T, N>: a wait-free single-producer single-consumer queue with inline storage, the only
// way (with TripleBuffer) that the flight daemon's threads hand data to each other (DESIGN.md §4).
// N must be a power of two; the queue holds N elements (head and tail are free-running 64-bit
// counters, so they never wrap in practice). try_push() on a full queue returns false and counts the drop on the producer side.
//
// Time: O(1), no locks, no system calls; each side touches the other's index only when its cached
// copy says the queue looks full (producer) or empty (consumer).
// Memory: N * sizeof(T) + 4 cache lines inline.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace tape::rt {

inline constexpr std::size_t kCacheLine = 64;

template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscQueue capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue holds plain data");

 public:
  static constexpr std::size_t capacity() { return N; }

  // Producer side.
  bool try_push(const T& v) {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t - head_cache_ == N) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (t - head_cache_ == N) {
        drops_.store(drops_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    buf_[t & (N - 1)] = v;
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

  // Consumer side.
  bool try_pop(T& out) {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (h == tail_cache_) return false;
    }
    out = buf_[h & (N - 1)];
    head_.store(h + 1, std::memory_order_release);
    return true;
  }

  // Consumer side: copies up to `max` elements from `skip` past the front without removing them;
  // returns how many. For a consumer that forwards what it holds before it takes it (the
  // simulator's vehicle link). O(copied).
  std::size_t peek(std::size_t skip, T* out, std::size_t max) {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    tail_cache_ = tail_.load(std::memory_order_acquire);
    std::size_t n = 0;
    for (std::uint64_t i = h + skip; i < tail_cache_ && n < max; ++i) out[n++] = buf_[i & (N - 1)];
    return n;
  }

  // Either side; exact only when the other side is idle.
  std::size_t size_approx() const {
    return static_cast<std::size_t>(tail_.load(std::memory_order_acquire) -
                                    head_.load(std::memory_order_acquire));
  }
  bool empty_approx() const { return size_approx() == 0; }
  // Pushes refused because the queue was full.
  std::uint64_t drops() const { return drops_.load(std::memory_order_relaxed); }

 private:
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  // written by the consumer
  std::uint64_t tail_cache_ = 0;                             // consumer's copy of tail_
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};  // written by the producer
  std::uint64_t head_cache_ = 0;                             // producer's copy of head_
  std::atomic<std::uint64_t> drops_{0};
  alignas(kCacheLine) T buf_[N];
};

}  // namespace tape::rt
