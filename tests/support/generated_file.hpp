#pragma once
// Checks a checked-in generated file (deploy/config/*.yaml) against the text the code writes now;
// on a difference the failure says how to regenerate it.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace splatmap::test {

/// `what` names the generator in the message, e.g. "format_daemon_config(DaemonConfig{})";
/// the expected text is written to temp/`fresh_name` for the cp command it prints.
inline void expect_generated_file(const std::filesystem::path& path, const std::string& expected,
                                  const std::string& fresh_name, const std::string& what) {
  std::ifstream in(path);  // a missing file reads as empty: the message below says what to write
  const std::string actual((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (actual == expected) return;
  const std::filesystem::path fresh = std::filesystem::temp_directory_path() / fresh_name;
  std::ofstream(fresh) << expected;
  ADD_FAILURE() << path << " differs from " << what
                << "; after changing a default regenerate it: cp " << fresh << " " << path
                << "\n--- expected text:\n"
                << expected;
}

}  // namespace splatmap::test
