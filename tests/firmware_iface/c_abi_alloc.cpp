// For the C test program: the calling thread's heap allocations so far (the counting hooks).
#include <cstdint>

#include "tape/rt/alloc_guard.h"

extern "C" std::uint64_t tape_test_thread_allocations(void) { return tape::rt::thread_alloc_counts().allocations; }
extern "C" int tape_test_alloc_hooks_linked(void) { return tape::rt::alloc_hooks_linked() ? 1 : 0; }
