#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "service/daemon/systemd_notify.hpp"

namespace splatmap {
namespace {

using namespace std::chrono_literals;

/// What systemd's manager does for Type=notify: a datagram socket at $NOTIFY_SOCKET.
class FakeNotifySocket : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("splatmap_notify_" + std::to_string(::getpid()) + ".sock"))
                .string();
    ::unlink(path_.c_str());
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    ASSERT_GE(fd_, 0) << std::strerror(errno);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    ASSERT_LT(path_.size(), sizeof(addr.sun_path));
    std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
    ASSERT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0)
        << std::strerror(errno);
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  void TearDown() override {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
    if (fd_ >= 0) ::close(fd_);
    ::unlink(path_.c_str());
  }

  /// The next datagram; "(timeout)" if none arrives within a generous deadline.
  std::string receive() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, /*timeout_ms=*/5000) != 1) return "(timeout)";
    std::array<char, 4096> buf{};
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    return n < 0 ? "(error)" : std::string(buf.data(), static_cast<size_t>(n));
  }

  std::string path_;
  int fd_ = -1;
};

TEST_F(FakeNotifySocket, SendsEachMessage) {
  SystemdNotifier notifier;
  EXPECT_TRUE(notifier.active());
  EXPECT_EQ(notifier.watchdog_timeout(), 0us);
  notifier.ready();
  EXPECT_EQ(receive(), "READY=1");
  notifier.status("tracking 29.8 fps, 51234 Gaussians\nsecond line");
  EXPECT_EQ(receive(), "STATUS=tracking 29.8 fps, 51234 Gaussians second line");
  notifier.watchdog();
  EXPECT_EQ(receive(), "WATCHDOG=1");
  notifier.reloading();
  EXPECT_EQ(receive(), "RELOADING=1");
  notifier.ready();
  EXPECT_EQ(receive(), "READY=1");
  notifier.stopping();
  EXPECT_EQ(receive(), "STOPPING=1");
}

TEST_F(FakeNotifySocket, WatchdogTimeoutFromTheEnvironment) {
  ::setenv("WATCHDOG_USEC", "3000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  EXPECT_EQ(SystemdNotifier().watchdog_timeout(), 3s);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);  // meant for another
  EXPECT_EQ(SystemdNotifier().watchdog_timeout(), 0us);
  ::unsetenv("WATCHDOG_PID");  // no PID: for whoever reads it
  EXPECT_EQ(SystemdNotifier().watchdog_timeout(), 3s);
}

TEST_F(FakeNotifySocket, WithoutNotifySocketEveryCallIsANoOp) {
  ::unsetenv("NOTIFY_SOCKET");
  ::setenv("WATCHDOG_USEC", "3000000", 1);
  {
    SystemdNotifier outside;
    EXPECT_FALSE(outside.active());
    EXPECT_EQ(outside.watchdog_timeout(), 0us);  // nobody to feed
    outside.ready();
    outside.status("ignored");
    outside.watchdog();
    outside.reloading();
    outside.stopping();
  }
  // Datagrams arrive in order: if anything above had been sent, it would come first.
  ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  SystemdNotifier inside;
  inside.stopping();
  EXPECT_EQ(receive(), "STOPPING=1");
}

using Clock = ProgressWatchdog::Clock;

TEST(ProgressWatchdog, HealthyWhileProgressIsMade) {
  ProgressWatchdog w(1000ms);
  EXPECT_TRUE(w.healthy());  // construction counts as progress
  const Clock::time_point t0 = Clock::now();
  w.progress(t0);
  EXPECT_TRUE(w.healthy(t0 + 999ms));
  w.progress(t0 + 900ms);
  EXPECT_TRUE(w.healthy(t0 + 1800ms));
  EXPECT_FALSE(w.healthy(t0 + 1900ms));
}

TEST(ProgressWatchdog, StalledWithoutProgress) {
  ProgressWatchdog w(500ms);
  const Clock::time_point t0 = Clock::now();
  w.progress(t0);
  EXPECT_FALSE(w.healthy(t0 + 500ms));
  EXPECT_FALSE(w.healthy(t0 + 10s));
  w.progress(t0 + 10s);  // progress again: healthy again
  EXPECT_TRUE(w.healthy(t0 + 10s + 100ms));
}

TEST(ProgressWatchdog, IdleIsHealthyAndLeavingIdleRestartsTheClock) {
  ProgressWatchdog w(1s);
  const Clock::time_point t0 = Clock::now();
  w.progress(t0);
  w.set_idle(true, t0 + 200ms);  // the source ended; the daemon serves the last map
  EXPECT_TRUE(w.healthy(t0 + 1h));
  w.set_idle(false, t0 + 1h);  // e.g. a live device reconnected
  EXPECT_TRUE(w.healthy(t0 + 1h + 999ms));
  EXPECT_FALSE(w.healthy(t0 + 1h + 1s));
}

}  // namespace
}  // namespace splatmap
