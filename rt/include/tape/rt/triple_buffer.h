// TripleBuffer<T>: the latest value from one writer thread to one reader thread, lock-free and
// wait-free on both sides. The writer never blocks and never waits for the reader; the reader
// always gets the newest complete value (older unread values are overwritten, as a latest-value
// buffer should). Used for pose, the spool state and the newest plan between the daemon's tasks.
//
// Time: O(sizeof(T)) copy plus one atomic exchange per write or read. Memory: 3 * sizeof(T).
#pragma once

#include <atomic>
#include <cstdint>
#include <type_traits>

namespace tape::rt {

template <typename T>
class TripleBuffer {
  static_assert(std::is_trivially_copyable_v<T>, "TripleBuffer holds plain data");

 public:
  // Writer: fill the back slot, then publish it.
  T& write_slot() { return slot_[back_]; }
  void publish() {
    const std::uint8_t prev = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh),
                                               std::memory_order_acq_rel);
    back_ = prev & kIndex;
    writes_.fetch_add(1, std::memory_order_relaxed);
  }
  void write(const T& v) {
    write_slot() = v;
    publish();
  }

  // Reader: true and a new value in `out` if one was published since the last read; otherwise
  // `out` gets the previous value again and the result is false.
  bool read(T& out) {
    bool fresh = false;
    if (middle_.load(std::memory_order_relaxed) & kFresh) {
      const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = prev & kIndex;
      fresh = true;
    }
    out = slot_[front_];
    return fresh;
  }
  std::uint64_t writes() const { return writes_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kFresh = 0x4;
  static constexpr std::uint8_t kIndex = 0x3;
  T slot_[3]{};
  std::uint8_t back_ = 0;                  // writer's slot
  std::uint8_t front_ = 1;                 // reader's slot
  std::atomic<std::uint8_t> middle_{2};    // exchanged slot, with the fresh bit
  std::atomic<std::uint64_t> writes_{0};
};

}  // namespace tape::rt
