// The allocation guard: proof that a scope does no heap allocation. Test binaries (and the desk
// tool, which reports heap_allocations_after_init) link the tape_alloc_hooks target, which
// replaces the global operator new/delete and interposes malloc/calloc/realloc/free and the
// aligned variants, counting every call per thread. An AllocGuard counts what its own thread
// allocates while it is alive:
//
//   rt::AllocGuard guard;
//   run_whole_mission();
//   EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
//
// hooks_linked() is false when the hooks are missing, so a test can refuse to pass vacuously.
// With TAPE_ALLOC_ABORT=1 in the environment, the first allocation under a guard aborts, so a
// debugger shows where it came from. Under AddressSanitizer the malloc family belongs to ASan:
// only operator new is counted there.
//
// Time: O(1) per allocation (a thread-local increment). Memory: a few thread-local counters.
#pragma once

#include <cstddef>
#include <cstdint>

// 1 when AddressSanitizer instruments this build: GCC defines __SANITIZE_ADDRESS__, clang only
// answers __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define TAPE_HAS_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TAPE_HAS_ASAN 1
#endif
#endif
#ifndef TAPE_HAS_ASAN
#define TAPE_HAS_ASAN 0
#endif

namespace tape::rt {

struct AllocCounts {
  std::uint64_t allocations = 0;  // new, new[], malloc, calloc, realloc, aligned variants
  std::uint64_t frees = 0;
  std::uint64_t bytes = 0;
};

// Counts of the calling thread since it started.
AllocCounts thread_alloc_counts();
// Counts of the whole process (all threads) since it started.
AllocCounts process_alloc_counts();
// True when the counting hooks are linked into this binary.
bool alloc_hooks_linked();

class AllocGuard {
 public:
  AllocGuard();
  ~AllocGuard();
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;

  // Allocations made by this thread since the guard was made.
  std::uint64_t allocations() const;
  std::uint64_t bytes() const;
  // Size of the first allocation seen under the guard (0 if none).
  std::size_t first_size() const;
  // "N allocations, M bytes, first of K bytes" (a static buffer per thread).
  const char* describe() const;

 private:
  AllocCounts start_;
};

}  // namespace tape::rt
