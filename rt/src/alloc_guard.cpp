// The guard's side of the allocation counters. The counters live in rt/hooks/alloc_hooks.cpp (the
// tape_alloc_hooks target) and are reached through weak symbols: without the hooks every count is
// zero and alloc_hooks_linked() says so.
#include "tape/rt/alloc_guard.h"

#include <cstdio>
#include <cstdlib>

extern "C" {
__attribute__((weak)) void tape_alloc_hooks_thread(std::uint64_t* allocs, std::uint64_t* frees,
                                                   std::uint64_t* bytes);
__attribute__((weak)) void tape_alloc_hooks_process(std::uint64_t* allocs, std::uint64_t* frees,
                                                    std::uint64_t* bytes);
__attribute__((weak)) void tape_alloc_hooks_guard(int delta, int abort_on_alloc);
__attribute__((weak)) std::size_t tape_alloc_hooks_first_size();
}

namespace tape::rt {

AllocCounts thread_alloc_counts() {
  AllocCounts c;
  if (tape_alloc_hooks_thread) tape_alloc_hooks_thread(&c.allocations, &c.frees, &c.bytes);
  return c;
}

AllocCounts process_alloc_counts() {
  AllocCounts c;
  if (tape_alloc_hooks_process) tape_alloc_hooks_process(&c.allocations, &c.frees, &c.bytes);
  return c;
}

bool alloc_hooks_linked() { return tape_alloc_hooks_thread != nullptr; }

AllocGuard::AllocGuard() {
  const char* env = std::getenv("TAPE_ALLOC_ABORT");
  const int abort_on_alloc = env != nullptr && env[0] == '1';
  if (tape_alloc_hooks_guard) tape_alloc_hooks_guard(+1, abort_on_alloc);
  start_ = thread_alloc_counts();
}

AllocGuard::~AllocGuard() {
  if (tape_alloc_hooks_guard) tape_alloc_hooks_guard(-1, 0);
}

std::uint64_t AllocGuard::allocations() const {
  return thread_alloc_counts().allocations - start_.allocations;
}

std::uint64_t AllocGuard::bytes() const { return thread_alloc_counts().bytes - start_.bytes; }

std::size_t AllocGuard::first_size() const {
  return tape_alloc_hooks_first_size ? tape_alloc_hooks_first_size() : 0;
}

const char* AllocGuard::describe() const {
  static thread_local char buf[128];
  std::snprintf(buf, sizeof buf, "%llu allocations, %llu bytes, first of %zu bytes%s",
                static_cast<unsigned long long>(allocations()),
                static_cast<unsigned long long>(bytes()), first_size(),
                alloc_hooks_linked() ? "" : " (allocation hooks not linked!)");
  return buf;
}

}  // namespace tape::rt
