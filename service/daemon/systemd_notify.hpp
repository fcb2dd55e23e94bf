#pragma once
// systemd integration (Type=notify): READY, RELOADING, STOPPING, STATUS and WATCHDOG messages
// through sd_notify(3). Outside systemd (no NOTIFY_SOCKET) every call is a silent no-op.
// The watchdog is fed only while the pipeline makes progress: ProgressWatchdog decides, the
// daemon's main loop asks it before each feed.

#include <atomic>
#include <chrono>
#include <string_view>

namespace splatmap {

class SystemdNotifier {
 public:
  /// Reads NOTIFY_SOCKET and WATCHDOG_USEC/WATCHDOG_PID (sd_watchdog_enabled).
  SystemdNotifier();

  bool active() const { return active_; }  ///< NOTIFY_SOCKET is set
  /// The watchdog timeout systemd asked for; zero when the watchdog is off.
  std::chrono::microseconds watchdog_timeout() const { return watchdog_timeout_; }

  void ready();
  void reloading();  ///< RELOADING=1 (follow with ready())
  void stopping();
  void status(std::string_view text);  ///< STATUS=text (one line, shown by systemctl status)
  void watchdog();                     ///< WATCHDOG=1

 private:
  void send(std::string_view message);

  bool active_ = false;
  std::chrono::microseconds watchdog_timeout_{0};
};

/// Decides whether the pipeline is making progress. progress() is called whenever work gets
/// done (a frame tracked) and set_idle(true) while there is legitimately nothing to do (the
/// source ended and the daemon idles); healthy() is false
/// once no progress was seen for stall_timeout while not idle. Thread-safe: progress() comes
/// from the tracking thread, healthy() from the main loop.
class ProgressWatchdog {
 public:
  using Clock = std::chrono::steady_clock;

  explicit ProgressWatchdog(std::chrono::milliseconds stall_timeout);

  void progress(Clock::time_point now = Clock::now());
  void set_idle(bool idle, Clock::time_point now = Clock::now());
  bool healthy(Clock::time_point now = Clock::now()) const;

 private:
  std::chrono::milliseconds stall_timeout_;
  std::atomic<Clock::rep> last_progress_;  // Clock::time_point's count
  std::atomic<bool> idle_{false};
};

}  // namespace splatmap
