#pragma once
// A fake systemd notify socket (AF_UNIX datagram) collecting sd_notify messages with their
// arrival times, for the daemon's systemd tests.

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace splatmap::test {

class NotifySocket {
 public:
  using Clock = std::chrono::steady_clock;
  struct Message {
    Clock::time_point t;
    std::string text;
  };

  explicit NotifySocket(const std::filesystem::path& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    std::filesystem::remove(path);
    bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    timeval tv{0, 100000};  // recv wakes every 100 ms to check for shutdown
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    thread_ = std::thread([this] { receive(); });
  }
  ~NotifySocket() {
    done_ = true;
    thread_.join();
    close(fd_);
    std::filesystem::remove(path_);
  }

  std::string env() const { return "NOTIFY_SOCKET=" + path_.string(); }

  std::vector<Message> messages() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return messages_;
  }
  /// Messages whose text contains `needle`.
  std::vector<Message> matching(const std::string& needle) const {
    std::vector<Message> out;
    for (const Message& m : messages()) {
      if (m.text.find(needle) != std::string::npos) out.push_back(m);
    }
    return out;
  }

 private:
  void receive() {
    char buf[4096];
    while (!done_) {
      const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) continue;
      const std::lock_guard<std::mutex> lock(mutex_);
      messages_.push_back({Clock::now(), std::string(buf, static_cast<size_t>(n))});
    }
  }

  std::filesystem::path path_;
  int fd_ = -1;
  std::atomic<bool> done_{false};
  mutable std::mutex mutex_;
  std::vector<Message> messages_;
  std::thread thread_;
};

}  // namespace splatmap::test
