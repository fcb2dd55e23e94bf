#pragma once
// splatmapd's service loop. Threads:
//   main thread      signals (SIGTERM/SIGINT stop, SIGHUP reload), periodic status, systemd
//                    watchdog, map publication and snapshots; it waits in sigtimedwait, so
//                    it wakes for a signal or the next deadline, never polls
//   pipeline thread  SlamRunner: capture -> drop-oldest queue -> tracking (here) -> mapping
//   publisher        Publisher's two threads (poses/status, maps)
// The source may end: on_source_end says whether to exit, idle or loop (a fresh pipeline per
// pass, so a soak test sees memory return to its level). On stop, queued keyframes are mapped,
// the final map is published and a snapshot is written before run() returns.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "service/daemon/daemon_config.hpp"

namespace splatmap {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  ///< a runtime failure (a required bus, the data)
inline constexpr int kExitConfig = 78;  ///< EX_CONFIG: bad configuration (systemd: no restart)

struct DaemonOptions {
  std::filesystem::path config_path;  ///< re-read on SIGHUP; empty = nothing to reload
  bool resume = false;                ///< start from the latest snapshot in the state directory
  std::string log_level_override;     ///< --log-level, kept over the file's value on reload
};

/// Blocks SIGTERM, SIGINT, SIGHUP and SIGUSR1 in the calling thread; call it in main() before
/// any thread starts, so every thread inherits the mask and the main loop receives them.
void block_daemon_signals();

class Daemon {
 public:
  Daemon(DaemonConfig config, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Runs the service; returns the process exit code (kExitOk, kExitFailure, kExitConfig).
  int run();

  struct State;  // service/daemon/daemon_state.hpp (internal)

 private:
  std::unique_ptr<State> state_;
};

}  // namespace splatmap
