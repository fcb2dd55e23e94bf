#pragma once
// A child process for tests that run the daemon and bus clients: fork + execv, output to a log
// file, signals, and a bounded wait. The child is killed if the test ends while it runs.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/time_scale.hpp"

namespace splatmap::test {

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ChildProcess {
 public:
  /// Starts argv[0] with argv; `env` ("NAME=value") is added to this process's environment, and
  /// "NAME=$PID" is replaced by the child's own pid (e.g. WATCHDOG_PID). stdout and stderr go
  /// to `log`.
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env,
               const std::filesystem::path& log) {
    // Everything is built before fork(): between fork and exec a child of a multithreaded
    // process may only make async-signal-safe calls (no allocation).
    std::vector<std::string> envs;  // this environment, then `env` (a later name replaces)
    for (char** e = environ; *e != nullptr; ++e) envs.emplace_back(*e);
    std::string pid_name;  // "NAME=$PID": the digits are written in the child
    for (const std::string& mine : env) {
      const std::string name = mine.substr(0, mine.find('=') + 1);
      std::erase_if(envs, [&](const std::string& e) { return e.rfind(name, 0) == 0; });
      const bool pid = mine.size() > 5 && mine.compare(mine.size() - 5, 5, "=$PID") == 0;
      if (pid) pid_name = name;
      envs.push_back(pid ? name + std::string(20, '\0') : mine);
    }
    size_t pid_entry = SIZE_MAX;
    for (size_t i = 0; i < envs.size() && !pid_name.empty(); ++i) {
      if (envs[i].rfind(pid_name, 0) == 0) pid_entry = i;
    }
    std::vector<char*> args, envp;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    for (std::string& e : envs) envp.push_back(e.data());
    args.push_back(nullptr);
    envp.push_back(nullptr);
    const std::string log_path = log.string();
    pid_ = fork();
    if (pid_ != 0) return;
    if (pid_entry != SIZE_MAX)
      write_digits(getpid(), envp[pid_entry] + std::strlen(envp[pid_entry]));
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execve(args[0], args.data(), envp.data());
    _exit(127);
  }
  ~ChildProcess() {
    if (running()) {
      kill(pid_, SIGKILL);
      wait_for(std::chrono::seconds(5));
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !exit_code_; }
  void signal(int sig) const {
    if (pid_ > 0) kill(pid_, sig);
  }

  /// The exit code (128 + signal if killed by one), or nullopt if still running at the deadline
  /// (`timeout` x time_scale()).
  std::optional<int> wait_for(std::chrono::milliseconds timeout) {
    if (exit_code_) return exit_code_;
    const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
    for (;;) {  // waitpid has no timeout: poll it at 10 ms (tests only)
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return exit_code_;
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

 private:
  static void write_digits(long value, char* out) {  // async-signal-safe
    char digits[24];
    int n = 0;
    do {
      digits[n++] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value > 0);
    while (n > 0) *out++ = digits[--n];
    *out = '\0';
  }

  pid_t pid_ = -1;
  std::optional<int> exit_code_;
};

/// Waits until pred() is true or the timeout (x time_scale()) passes (polls at 20 ms); returns
/// pred().
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return pred();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace splatmap::test
