#pragma once
// Runs the built `splatmap` CLI (path in the SPLATMAP_CLI compile definition) as a child process.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace splatmap::test {

struct RunResult {
  int exit_code = -1;
  std::string output;
};

/// Runs a shell command line; returns its exit code and stdout (plus stderr if the line merges it).
inline RunResult run_shell(const std::string& cmd) {
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `PREFIX splatmap ARGS`; output is stdout only, or stdout + stderr with merge_stderr.
inline RunResult run_cli(const std::string& args, bool merge_stderr = false,
                         const std::string& prefix = "") {
  return run_shell(prefix + " '" + SPLATMAP_CLI + "' " + args +
                   (merge_stderr ? " 2>&1" : " 2>/dev/null"));
}

}  // namespace splatmap::test
