#include <gtest/gtest.h>

#include <filesystem>

#include "service/io/file_io.hpp"

namespace splatmap {
namespace {

TEST(FileIo, AtomicWriteCreatesFoldersAndLeavesNoTemp) {
  const auto dir = std::filesystem::temp_directory_path() / "splatmap_test_file_io";
  std::filesystem::remove_all(dir);
  const auto path = dir / "a" / "b.txt";
  ASSERT_FALSE(write_file_atomic(path, "hello").has_value());
  ASSERT_FALSE(write_file_atomic(path, "world!").has_value());  // replaces
  auto text = read_file_text(path);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text, "world!");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir / "a")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_EQ(read_file_text(dir / "missing").error().code, ErrorCode::kMissingFile);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace splatmap
