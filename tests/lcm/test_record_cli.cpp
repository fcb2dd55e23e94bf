// `splatmap record` end to end: exit codes, the summary line, a recording of a replay is the
// same log byte for byte, and `replay` / `run` accept lcmlog: sources.

#include <gtest/gtest.h>

#include "service/bus/lcmlog_source.hpp"
#include "service/io/file_io.hpp"
#include "tests/lcm/lcm_test_util.hpp"
#include "tests/support/cli_runner.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

TEST(RecordCli, RecordsAndReRecordsTheSameBytes) {
  const fs::path dir = test::temp_path("cli");
  fs::create_directories(dir);
  const fs::path first = dir / "first.lcmlog", second = dir / "second.lcmlog";
  auto r = test::run_cli(
      "record --source synthetic --frames 4 --max-frames 3 --out '" + first.string() + "'", true);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("recorded 3 frames (0 skipped) from synthetic"), std::string::npos)
      << r.output;
  r = test::run_cli(
      "record --source 'lcmlog:" + first.string() + "' --out '" + second.string() + "'", true);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("recorded 3 frames (0 skipped)"), std::string::npos) << r.output;
  auto a = read_file_text(first), b = read_file_text(second);
  ASSERT_TRUE(a && b);
  EXPECT_GT(a->size(), 3u * 640 * 480 * 7);  // rgb + depth, no mask
  EXPECT_TRUE(*a == *b) << "re-recorded log differs";
  r = test::run_cli(
      "replay --source 'lcmlog:" + first.string() + "' --out '" + (dir / "replay").string() + "'",
      true);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 frames delivered, 0 skipped"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(RecordCli, ExitCodes) {
  const fs::path dir = test::temp_path("cli_codes");
  fs::create_directories(dir);
  auto r = test::run_cli("record --source bogus --out '" + (dir / "x.lcmlog").string() + "'", true);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_cli("record --source lcmlog:/nonexistent_splatmap/in.lcmlog --out '" +
                        (dir / "x.lcmlog").string() + "'",
                    true);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent_splatmap/in.lcmlog"), std::string::npos) << r.output;
  r = test::run_cli("record --source synthetic --frames 1 --out /nonexistent_splatmap/o.lcmlog",
                    true);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  r = test::run_cli("record --source synthetic", true);  // --out is required
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace splatmap
