#pragma once
// Reads config structs out of their headers, for the tests that check a field table
// (visit_*_config_fields) against the structs: each documented data member's dotted name and its
// doc comment.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <span>
#include <string>

namespace splatmap::test {

/// A config struct to scan: the header defining it (relative to the source root), the struct's
/// name, and the dotted prefix of its members in the table ("" at the top level).
struct ConfigStructSpec {
  const char* header;
  const char* name;
  const char* prefix;
};

/// Data members of `spec`'s struct: dotted name -> doc (a `///<` after the member, continuation
/// `///<` lines joined by a space, or the `///` lines above it). Members of a config struct type
/// are sections, not fields; each must be one of `scanned` (a test failure otherwise).
inline void scan_config_struct(const std::filesystem::path& source_root,
                               const ConfigStructSpec& spec,
                               std::span<const ConfigStructSpec> scanned,
                               std::map<std::string, std::string>& out) {
  std::ifstream in(source_root / spec.header);
  ASSERT_TRUE(in) << spec.header;
  const std::regex open("^struct " + std::string(spec.name) + " \\{");
  const std::regex member(
      R"(^\s*([A-Za-z_][\w:<>]*)\s+([a-z_]\w*)\s*(=[^;]*|\{[^;]*\})?;\s*(///<\s*(.*))?$)");
  const std::regex continuation(R"(^\s*///<?\s*(.*)$)");
  std::string line, pending_doc, last;
  int depth = 0;
  while (depth == 0 && std::getline(in, line)) depth = std::regex_search(line, open) ? 1 : 0;
  ASSERT_EQ(depth, 1) << "struct " << spec.name << " not found in " << spec.header;
  std::smatch m;
  while (depth > 0 && std::getline(in, line)) {
    if (depth == 1 && std::regex_match(line, m, member)) {
      last = spec.prefix + m[2].str();
      const std::string type = m[1].str();
      if (type.size() > 6 && type.ends_with("Config")) {
        const std::string nested = type.substr(type.rfind(':') + 1);
        const bool listed =
            std::any_of(scanned.begin(), scanned.end(),
                        [&](const ConfigStructSpec& s) { return nested == s.name; });
        EXPECT_TRUE(listed) << last << ": nested config " << type << " is not in kStructs";
        last.clear();
      } else {
        out[last] = m[4].matched ? m[5].str() : pending_doc;
      }
      pending_doc.clear();
    } else if (depth == 1 && std::regex_match(line, m, continuation)) {
      if (line.find("///<") != std::string::npos && !last.empty()) {
        out[last] += " " + m[1].str();  // continuation of the previous member's doc
      } else {
        pending_doc += (pending_doc.empty() ? "" : " ") + m[1].str();  // doc above a member
      }
    } else {
      last.clear();
      pending_doc.clear();
    }
    depth += static_cast<int>(std::count(line.begin(), line.end(), '{')) -
             static_cast<int>(std::count(line.begin(), line.end(), '}'));
  }
}

/// scan_config_struct of each of `specs`, nested sections looked up among them.
inline void scan_config_structs(const std::filesystem::path& source_root,
                                std::span<const ConfigStructSpec> specs,
                                std::map<std::string, std::string>& out) {
  for (const ConfigStructSpec& spec : specs) scan_config_struct(source_root, spec, specs, out);
}

}  // namespace splatmap::test
