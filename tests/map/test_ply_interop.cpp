// Interop with the independent PyPI reader/writer plyfile (tests/map/check_ply_plyfile.py).
// Fails, not skips, when plyfile is missing: CI installs it (see cmake/SplatmapDependencies.cmake).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "map_fixtures.hpp"
#include "service/io/map_file.hpp"

namespace splatmap {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("splatmap_test_map_" + std::to_string(::getpid()) + "_" + name);
}

/// Runs check_ply_plyfile.py with `args` (already quoted) and returns its exit code.
int run_script(const std::string& args) {
  const std::string python = SPLATMAP_PYTHON;
  const std::string script = std::string(SPLATMAP_TEST_SOURCE_DIR) + "/map/check_ply_plyfile.py";
  EXPECT_FALSE(python.empty()) << "configure found no Python interpreter (SPLATMAP_PYTHON)";
  const std::string cmd = "'" + python + "' '" + script + "' " + args;
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(PlyInterop, PlyfileReadsOurFiles) {
  for (const auto& [degree, n] : {std::pair{0, 11}, std::pair{3, 7}}) {
    const auto path = temp_path("ours_d" + std::to_string(degree) + ".ply");
    ASSERT_FALSE(
        write_ply_file(path, test::formula_map(degree, static_cast<size_t>(n))).has_value());
    EXPECT_EQ(run_script("check '" + path.string() + "' " + std::to_string(degree) + " " +
                         std::to_string(n)),
              0)
        << "plyfile disagrees with " << path << " (exit 2: plyfile not installed in "
        << SPLATMAP_PYTHON << ")";
    std::filesystem::remove(path);
  }
}

TEST(PlyInterop, WeReadPlyfileFiles) {
  const auto path = temp_path("plyfile_written.ply");
  ASSERT_EQ(run_script("write '" + path.string() + "'"), 0)
      << "plyfile could not write (exit 2: plyfile not installed in " << SPLATMAP_PYTHON << ")";
  auto map = read_ply_file(path);
  ASSERT_TRUE(map) << map.error().to_string();
  EXPECT_TRUE(test::maps_bit_equal(test::formula_map(1, 5), *map));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace splatmap
