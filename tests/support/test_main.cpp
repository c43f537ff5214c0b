// gtest main for every test binary: refuses to run when the allocation hooks are missing, so an
// allocation-guard assertion can never pass because nothing was counted.
#include <gtest/gtest.h>

#include <cstdio>

#include "tape/rt/alloc_guard.h"

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  if (!tape::rt::alloc_hooks_linked()) {
    std::fprintf(stderr, "test binary built without tape_alloc_hooks: allocation guards would be vacuous\n");
    return 2;
  }
  return RUN_ALL_TESTS();
}
