#pragma once
// Tests that cannot run here (a missing data folder, Python package or tool) say why: skipped,
// and shown as such by ctest, outside CI; failed under CI=true, so a CI machine that lacks a
// prerequisite cannot pass by running less.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace splatmap::test {

/// True under CI=true, where a missing prerequisite fails the test instead of skipping it.
inline bool prerequisites_required() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace splatmap::test

/// Skips the test with `why` (a stream expression), or fails it under CI=true.
#define SPLATMAP_SKIP_OR_FAIL(why)                                      \
  do {                                                                  \
    if (::splatmap::test::prerequisites_required()) {                   \
      GTEST_FAIL() << "CI=true and a prerequisite is missing: " << why; \
    }                                                                   \
    GTEST_SKIP() << why;                                                \
  } while (0)
