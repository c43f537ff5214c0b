#include "tape/rt/assert.h"

#include <cstdio>
#include <cstdlib>

namespace tape::rt {

void assert_fail(const char* expr, const char* file, int line) noexcept {
  std::fprintf(stderr, "tape: assertion failed: %s at %s:%d\n", expr, file, line);
  std::abort();
}

}  // namespace tape::rt
