// The tests' skip policy (tests/support/skip.hpp): CI=true turns a missing prerequisite into a
// failure; anything else keeps the skip.

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "tests/support/skip.hpp"

namespace splatmap {
namespace {

TEST(SkipPolicy, OnlyCiTrueRequiresEveryPrerequisite) {
  const char* was = std::getenv("CI");
  const std::optional<std::string> saved = was ? std::optional<std::string>(was) : std::nullopt;
  setenv("CI", "true", 1);
  EXPECT_TRUE(test::prerequisites_required());
  setenv("CI", "false", 1);
  EXPECT_FALSE(test::prerequisites_required());
  unsetenv("CI");
  EXPECT_FALSE(test::prerequisites_required());
  if (saved) setenv("CI", saved->c_str(), 1);
}

}  // namespace
}  // namespace splatmap
