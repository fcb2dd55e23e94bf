#pragma once
// Locating the shared real sequences; tests that need them skip with a clear message when absent
// (and fail under CI=true: SPLATMAP_SKIP_OR_FAIL).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/skip.hpp"

namespace splatmap::test {

inline std::filesystem::path data_dir() { return SPLATMAP_DATA_DIR; }

/// Path of a shared data item, or empty if missing (call SKIP_WITHOUT_DATA first).
inline std::filesystem::path data_path(const std::string& rel) { return data_dir() / rel; }

}  // namespace splatmap::test

#define SKIP_WITHOUT_DATA(rel)                                                              \
  do {                                                                                      \
    if (!std::filesystem::exists(::splatmap::test::data_path(rel))) {                       \
      SPLATMAP_SKIP_OR_FAIL("shared data not found: " << ::splatmap::test::data_path(rel)   \
                                                      << " (set -DSPLATMAP_DATA_DIR=...)"); \
    }                                                                                       \
  } while (0)
