// The memory plan: every component declares what it needs from its limits, the plan adds it up,
// one block of that size is obtained once at start-up (allocated by the Linux programs, or handed
// in by flight firmware through the C ABI), and the components carve their pieces from it in the
// same order. The carver checks each piece against the plan (name and size), so a component whose
// declaration and init drift apart fails at start-up, not in flight.
//
//   MemoryPlan plan;  Map::plan(plan, limits);  Tsp::plan(plan, limits);
//   MemoryBlock block = MemoryBlock::allocate(plan.total_bytes());   // or MemoryBlock::wrap(...)
//   Carver carver(plan, block);  map.init(carver, limits);  tsp.init(carver, limits);
//   if (!carver.ok()) ... carver.error() names the piece
//
// Every piece is aligned to a cache line. Time: O(1) per declared piece. Memory: the plan holds up
// to kMaxEntries entries (about 2 kB).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <new>
#include <type_traits>

namespace tape::rt {

class MemoryPlan {
 public:
  static constexpr std::size_t kMaxEntries = 96;
  static constexpr std::size_t kAlign = 64;

  struct Entry {
    const char* name;  // static string
    std::size_t bytes;
    std::size_t offset;
  };

  // Declares `count` objects of T named `name` (a string literal: the plan keeps the pointer).
  template <typename T>
  void add(const char* name, std::size_t count) {
    static_assert(alignof(T) <= kAlign);
    add_bytes(name, sizeof(T) * count);
  }
  void add_bytes(const char* name, std::size_t bytes);

  std::size_t total_bytes() const { return total_; }
  std::size_t entry_count() const { return count_; }
  const Entry& entry(std::size_t i) const { return entries_[i]; }
  // True if more than kMaxEntries pieces were declared (the rest are not in the plan).
  bool overflowed() const { return overflowed_; }
  // Bytes of all entries whose name starts with `prefix` (e.g. "map.").
  std::size_t bytes_with_prefix(const char* prefix) const;
  // One line per piece and the total, for start-up logs.
  void print(std::FILE* out) const;

 private:
  Entry entries_[kMaxEntries]{};
  std::size_t count_ = 0;
  std::size_t total_ = 0;
  bool overflowed_ = false;
};

// One contiguous block, cache-line aligned, prefaulted (zeroed) so that first use in a cycle does
// not page-fault; allocate() makes a block of 2 MiB or more 2 MiB-aligned, in transparent huge
// pages where the kernel grants them (madvise). Owning when made by allocate(); borrowed when
// made by wrap().
class MemoryBlock {
 public:
  MemoryBlock() = default;
  ~MemoryBlock();
  MemoryBlock(MemoryBlock&& o) noexcept;
  MemoryBlock& operator=(MemoryBlock&& o) noexcept;
  MemoryBlock(const MemoryBlock&) = delete;
  MemoryBlock& operator=(const MemoryBlock&) = delete;

  // The start-up allocation. An empty block (data() == nullptr) if the system is out of memory.
  static MemoryBlock allocate(std::size_t bytes);
  // Caller-provided memory (the C ABI); it must outlive the block and be kAlign-aligned.
  static MemoryBlock wrap(void* mem, std::size_t bytes);

  void* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  void* data_ = nullptr;
  std::size_t size_ = 0;
  bool owned_ = false;
};

class Carver {
 public:
  Carver(const MemoryPlan& plan, const MemoryBlock& block)
      : Carver(plan, block.data(), block.size()) {}
  Carver(const MemoryPlan& plan, void* base, std::size_t size);

  // The next piece, which must be the plan's next entry with the same name and size; T is
  // value-initialised. nullptr (and ok() false) on any mismatch or if the block is too small.
  template <typename T>
  T* take(const char* name, std::size_t count) {
    static_assert(std::is_trivially_destructible_v<T>, "carved memory is never destroyed");
    void* p = take_bytes(name, sizeof(T) * count);
    if (!p) return nullptr;
    T* t = static_cast<T*>(p);
    for (std::size_t i = 0; i < count; ++i) ::new (static_cast<void*>(t + i)) T();
    return t;
  }
  void* take_bytes(const char* name, std::size_t bytes);

  bool ok() const { return error_[0] == '\0'; }
  // True when every declared piece was taken.
  bool complete() const { return ok() && next_ == plan_.entry_count(); }
  const char* error() const { return error_; }

 private:
  const MemoryPlan& plan_;
  unsigned char* base_;
  std::size_t size_;
  std::size_t next_ = 0;
  char error_[160] = {};
};

}  // namespace tape::rt
