// Assertions for the real-time layers. TAPE_ASSERT is always on: a broken invariant on the flight
// computer stops the process with the file and line (the supervisor restarts it) rather than
// flying on with corrupt state. TAPE_DASSERT is for hot inner loops and is compiled out in NDEBUG.
#pragma once

namespace tape::rt {
[[noreturn]] void assert_fail(const char* expr, const char* file, int line) noexcept;
}

#define TAPE_ASSERT(e) ((e) ? static_cast<void>(0) : ::tape::rt::assert_fail(#e, __FILE__, __LINE__))
#ifdef NDEBUG
#define TAPE_DASSERT(e) static_cast<void>(0)
#else
#define TAPE_DASSERT(e) TAPE_ASSERT(e)
#endif
