#include "service/daemon/systemd_notify.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace splatmap {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  active_ = socket != nullptr && socket[0] != '\0';
  uint64_t usec = 0;
  if (active_ && sd_watchdog_enabled(/*unset_environment=*/0, &usec) > 0) {
    watchdog_timeout_ = std::chrono::microseconds(usec);
  }
}

void SystemdNotifier::ready() { send("READY=1"); }

void SystemdNotifier::reloading() { send("RELOADING=1"); }

void SystemdNotifier::stopping() { send("STOPPING=1"); }

void SystemdNotifier::status(std::string_view text) {
  std::string message = "STATUS=" + std::string(text);
  std::replace(message.begin(), message.end(), '\n', ' ');  // one line
  send(message);
}

void SystemdNotifier::watchdog() { send("WATCHDOG=1"); }

void SystemdNotifier::send(std::string_view message) {
  if (!active_) return;
  // A failed notification changes nothing for the daemon (systemd would time it out), so the
  // result is not reported.
  sd_notify(/*unset_environment=*/0, std::string(message).c_str());
}

ProgressWatchdog::ProgressWatchdog(std::chrono::milliseconds stall_timeout)
    : stall_timeout_(stall_timeout), last_progress_(Clock::now().time_since_epoch().count()) {}

void ProgressWatchdog::progress(Clock::time_point now) {
  last_progress_.store(now.time_since_epoch().count());
}

void ProgressWatchdog::set_idle(bool idle, Clock::time_point now) {
  // The stall clock restarts when work resumes.
  if (idle_.exchange(idle) && !idle) progress(now);
}

bool ProgressWatchdog::healthy(Clock::time_point now) const {
  const Clock::time_point last{Clock::duration(last_progress_.load())};
  return idle_.load() || now - last < stall_timeout_;
}

}  // namespace splatmap
