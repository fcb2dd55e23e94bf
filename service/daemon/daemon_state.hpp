#pragma once
// Daemon internals shared by daemon.cpp (lifecycle, pipeline thread) and daemon_tasks.cpp (the
// main thread's periodic work). Not part of the daemon's interface.

#include <pthread.h>

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "service/bus/dds_bus.hpp"
#include "service/bus/lcm_bus.hpp"
#include "service/daemon/daemon.hpp"
#include "service/daemon/publisher.hpp"
#include "service/daemon/snapshot_store.hpp"
#include "service/daemon/systemd_notify.hpp"
#include "service/runtime/thread_pool.hpp"

namespace splatmap {

using DaemonClock = std::chrono::steady_clock;

/// Poses kept for snapshots: the most recent ones (at 30 Hz about 2.4 hours); older ones are
/// dropped in halves so the trajectory's memory stays bounded on a long run.
inline constexpr size_t kMaxTrajectoryPoses = size_t{1} << 18;

struct Daemon::State {
  State(DaemonConfig c, DaemonOptions o);

  DaemonConfig config;
  DaemonOptions options;
  SystemdNotifier notifier;
  ProgressWatchdog watchdog;
  DaemonClock::time_point started = DaemonClock::now();
  PipelinePools pools{config.pipeline};  // the passes' pipelines run on these (outlive them)

  std::unique_ptr<bus::MaskInbox> masks;  // masking.semantic bus: filled by dds (outlives it)
  std::unique_ptr<bus::DdsBus> dds;
  std::unique_ptr<bus::LcmBus> lcm;
  std::vector<std::unique_ptr<MessageSink>> sinks;
  std::unique_ptr<Publisher> publisher;
  std::unique_ptr<SnapshotStore> store;
  std::unique_ptr<FrameSource> first_source;  // opened before READY, used by the first pass
  std::optional<LoadedSnapshot> resume_from;

  pthread_t main_thread{};
  std::thread pipeline_thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> pipeline_done{false};
  std::atomic<bool> status_now{false};       // source_state changed: publish a status now (SIGUSR1)
  std::atomic<bool> pipeline_failed{false};  // the source could not be reopened (loop)
  std::array<std::atomic<bool>, static_cast<size_t>(ErrorCode::kCount)> skip_logged{};
  std::atomic<bool> bus_error_logged{false};
  std::atomic<bool> prior_error_logged{false};  // masking.semantic failed on a frame

  // Written by the pipeline thread, read by the main thread; guarded by `mutex`.
  std::mutex mutex;
  std::unique_ptr<SlamPipeline> pipeline;  // the current pass's (kept after the last pass)
  const SlamRunner* runner = nullptr;      // the current pass's, null between passes
  FrameSource* source = nullptr;           // the current pass's (interrupt() on stop)
  RunnerStats finished;                    // counts of the passes that ended
  std::string source_name;
  std::string source_state = "starting";
  std::optional<FrameResult> last;
  int64_t frames_tracked = 0;
  int64_t keyframes = 0;
  int64_t lost_frames = 0;
  double masked_fraction = 0.0;  // of the last tracked frame
  double mask_iou_sum = 0.0;     // over the frames with a reference mask
  int64_t mask_iou_frames = 0;
  int64_t prior_failures = 0;
  int64_t version_base = 0;  // map versions of earlier passes, so versions keep increasing
  Trajectory trajectory;
  // Written by the mapping thread (on_mapped), guarded by `mutex`.
  int64_t map_cap = 0;        // the cap in Gaussians in force (0 = none)
  int64_t compactions = 0;    // compaction runs
  int64_t throttled = 0;      // Gaussians expansion did not add because of the cap
  int64_t breaker_trips = 0;  // keyframes whose M_geo the circuit breaker dropped
  MapMemory map_memory;       // bytes that grow with the map, after the last keyframe

  // Main thread only.
  int64_t errors = 0;  // snapshot writes that failed
  bool stall_logged = false;
  bool mask_rejection_logged = false;
  int64_t status_frames = 0;
  DaemonClock::time_point status_time = started;
  int64_t published_version = 0;
  int64_t snapshot_version = 0;
  int64_t snapshot_frame = -1;  // frame_index of the last snapshot
  DaemonClock::time_point next_status;
  DaemonClock::time_point next_map;
  DaemonClock::time_point next_snapshot;
  DaemonClock::time_point next_watchdog;
  DaemonClock::time_point next_heap_release;
};

// daemon_tasks.cpp: the main thread's work.
bus::StatusMessage make_status(Daemon::State& s);
void publish_status(Daemon::State& s);
/// Publishes the current map if it changed since the last publication.
void publish_map(Daemon::State& s);
/// Writes a snapshot if the map or the trajectory changed since the last one (or `force`), unless
/// there is no map or it is empty. Returns false if a write failed (logged and counted).
bool write_snapshot(Daemon::State& s, bool force);
/// Re-reads the config file (SIGHUP) and applies what can change while running.
void reload_config(Daemon::State& s);
/// Runs the periodic tasks that are due; returns the time of the next one.
DaemonClock::time_point run_due_tasks(Daemon::State& s, DaemonClock::time_point now);
double resident_mib();
/// Heap bytes the allocator has handed out and not had back (glibc; 0 elsewhere), MiB.
double heap_in_use_mib();
/// Seconds between returns of the allocator's free pages to the system (release_free_heap).
inline constexpr double kHeapReleasePeriodS = 5.0;
/// Returns the free pages of every malloc arena to the system (glibc malloc_trim; a no-op
/// elsewhere). Without it the daemon's RSS grows over hours: each thread's arena keeps the
/// pages of the map copies, keyframes and messages it freed (measured in a soak: 264 MB held
/// for 113 MB in use, 13 arenas).
void release_free_heap();
/// Blocks of this size and more are mappings of their own (configure_heap).
inline constexpr int kMmapThresholdBytes = 128 * 1024;
/// Fixes the allocator's mmap threshold at kMmapThresholdBytes (glibc M_MMAP_THRESHOLD; a no-op
/// elsewhere), so a freed large block (map copies, keyframe images, raster buffers, messages)
/// leaves the resident set at once. glibc's default threshold starts there but rises with each
/// large block freed, up to 32 MiB, and then such blocks come from the threads' arenas, which
/// keep their pages: measured at the 100k cap, peak RSS 414 MiB for 191 MiB in use (279 MiB
/// with the threshold fixed). Call before any thread starts.
void configure_heap();

/// A period in seconds as milliseconds (config values are validated to be 10 ms .. a day).
inline std::chrono::milliseconds period_ms(double s) {
  return std::chrono::milliseconds(static_cast<int64_t>(s * 1000.0));
}
/// Watchdog messages per WATCHDOG_USEC: systemd's sd_watchdog_enabled(3) advises at least two.
inline constexpr int kWatchdogFeedsPerTimeout = 3;

}  // namespace splatmap
