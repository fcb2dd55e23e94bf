// The daemon main thread's periodic work: status, map publication, snapshots, the watchdog and
// SIGHUP reloads.

#include <spdlog/spdlog.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "service/config/daemon_config_file.hpp"
#include "service/daemon/daemon_state.hpp"

namespace splatmap {
namespace {

/// The current map and its daemon-wide version (null before the first keyframe is mapped).
std::shared_ptr<const GaussianMap> current_map(Daemon::State& s, int64_t& version) {
  const std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.pipeline) return nullptr;
  int64_t v = 0;
  std::shared_ptr<const GaussianMap> map = s.pipeline->map_snapshot(&v);
  version = s.version_base + v;
  return map;
}

void feed_watchdog(Daemon::State& s, DaemonClock::time_point now) {
  if (s.watchdog.healthy(now)) {
    s.notifier.watchdog();
    s.stall_logged = false;
  } else if (!s.stall_logged) {
    s.stall_logged = true;
    spdlog::error("pipeline made no progress for {:.0f} s: not feeding the systemd watchdog",
                  s.config.publish.stall_timeout_s);
  }
}

/// The masking counts worth a status line: what is non-zero, and bus masks when they are used.
std::string masking_detail(const Daemon::State& s, const bus::MaskingCounts& c) {
  std::string out;
  if (s.masks) out += fmt::format(", {} bus masks", c.masks_received);
  if (c.masks_rejected > 0) out += fmt::format(", {} refused", c.masks_rejected);
  if (c.prior_failures > 0) out += fmt::format(", prior failed on {} frames", c.prior_failures);
  if (std::isfinite(c.mask_iou)) out += fmt::format(", IoU {:.2f}", c.mask_iou);
  if (c.breaker_trips > 0) out += fmt::format(", {} breaker trips", c.breaker_trips);
  return out;
}

}  // namespace

double resident_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    constexpr std::string_view kKey = "VmRSS:";
    if (line.rfind(kKey, 0) == 0) return std::stod(line.substr(kKey.size())) / 1024.0;  // kB
  }
  return 0.0;
}

double heap_in_use_mib() {
#if defined(__GLIBC__)
  const struct mallinfo2 info = mallinfo2();
  return static_cast<double>(info.uordblks + info.hblkhd) / (1024.0 * 1024.0);
#else
  return 0.0;
#endif
}

void release_free_heap() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

void configure_heap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
#endif
}

bus::StatusMessage make_status(Daemon::State& s) {
  bus::StatusMessage m;
  const auto now = DaemonClock::now();
  m.uptime_s = std::chrono::duration<double>(now - s.started).count();
  m.rss_mib = resident_mib();
  const std::lock_guard<std::mutex> lock(s.mutex);
  if (s.last) {
    m.t_s = s.last->t_s;
    m.frame_index = s.last->index;
    m.state = s.last->state;
    m.quality = s.last->quality;
    m.map_size = s.last->map_size;
  }
  if (s.pipeline) {
    int64_t v = 0;
    if (auto map = s.pipeline->map_snapshot(&v)) m.map_size = static_cast<int64_t>(map->size());
    m.map_version = s.version_base + v;
  }
  const double dt = std::chrono::duration<double>(now - s.status_time).count();
  m.fps = dt > 0.0 ? static_cast<double>(s.frames_tracked - s.status_frames) / dt : 0.0;
  s.status_frames = s.frames_tracked;
  s.status_time = now;
  m.frames_read = s.finished.frames_read;
  m.frames_skipped = s.finished.frames_skipped;
  m.frames_dropped = s.finished.frames_dropped;
  m.keyframes_dropped = s.finished.keyframes_dropped;
  if (s.runner) {
    const RunnerCounters& c = s.runner->counters();
    m.frames_read += c.frames_read.load();
    m.frames_skipped += c.frames_skipped.load();
    m.frames_dropped += c.frames_dropped.load();
    m.keyframes_dropped += c.keyframes_dropped.load();
  }
  m.keyframes = s.keyframes;
  m.lost_frames = s.lost_frames;
  m.map_cap = s.map_cap;
  m.compactions = s.compactions;
  m.throttled = s.throttled;
  m.map_memory = s.map_memory;
  m.masking.masked_fraction = s.masked_fraction;
  if (s.mask_iou_frames > 0) {
    m.masking.mask_iou = s.mask_iou_sum / static_cast<double>(s.mask_iou_frames);
  }
  m.masking.prior_failures = s.prior_failures;
  m.masking.breaker_trips = s.breaker_trips;
  if (s.masks) {
    m.masking.masks_received = s.masks->received();
    m.masking.masks_rejected = s.masks->rejected();
  }
  m.publish_dropped = s.publisher ? s.publisher->dropped() : 0;
  m.errors = s.errors + (s.publisher ? s.publisher->errors() : 0);
  m.source = s.source_name;
  m.source_state = s.source_state;
  if (s.source != nullptr && s.source_state == "streaming") {  // a camera: its own state
    if (std::string device = s.source->device_state(); !device.empty()) m.source_state = device;
  }
  return m;
}

void publish_status(Daemon::State& s) {
  const bus::StatusMessage m = make_status(s);
  if (m.masking.masks_rejected > 0 && !s.mask_rejection_logged) {
    s.mask_rejection_logged = true;
    spdlog::warn(
        "{}: refused a message: {} (further ones are counted on the status topic as "
        "masks_rejected)",
        s.config.dds.mask_topic, s.masks->first_rejection());
  }
  s.publisher->status(m);
  const int64_t cap = m.map_cap, compactions = m.compactions;
  const MapMemory& memory = m.map_memory;
  constexpr double kMiB = 1024.0 * 1024.0;
  spdlog::info(
      "status: frame {} {} {:.1f} fps (coverage {:.2f}, {} lost) | map {}/{} Gaussians v{}, {} "
      "compactions, {:.0f} MiB (copies {:.0f}, optimiser {:.0f}, rasterizers {:.0f}, keyframes "
      "{:.0f}) | masked {:.0f} %{} | rss {:.0f} MiB (heap {:.0f} in use) | dropped {} frames, "
      "{} keyframes, {} messages | skipped {} | errors {} | source {}",
      m.frame_index, tracking_state_name(m.state), m.fps, m.quality.coverage, m.lost_frames,
      m.map_size, cap > 0 ? std::to_string(cap) : "uncapped", m.map_version, compactions,
      memory.total() / kMiB, memory.map_copies / kMiB, memory.optimizer / kMiB,
      memory.rasterizers / kMiB, memory.keyframes / kMiB, 100.0 * m.masking.masked_fraction,
      masking_detail(s, m.masking), m.rss_mib, heap_in_use_mib(), m.frames_dropped,
      m.keyframes_dropped, m.publish_dropped, m.frames_skipped, m.errors, m.source_state);
  s.notifier.status(fmt::format("{} {:.1f} fps, map {} Gaussians, {:.0f} MiB, source {}",
                                tracking_state_name(m.state), m.fps, m.map_size, m.rss_mib,
                                m.source_state));
}

void publish_map(Daemon::State& s) {
  int64_t version = 0;
  std::shared_ptr<const GaussianMap> map = current_map(s, version);
  if (!map || version == s.published_version) return;
  double t_s = 0.0;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.last) t_s = s.last->t_s;
  }
  s.publisher->map(bus::MapMessage{version, t_s, std::move(map)});
  s.published_version = version;
}

bool write_snapshot(Daemon::State& s, bool force) {
  int64_t version = 0;
  const std::shared_ptr<const GaussianMap> map = current_map(s, version);
  if (!map || map->empty()) return true;
  SnapshotManifest manifest;
  Trajectory trajectory;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.last) {
      manifest.frame_index = s.last->index;
      manifest.t_s = s.last->t_s;
      manifest.last_T_w_c = s.last->T_w_c;
    } else if (s.resume_from) {  // resumed, nothing tracked since: keep the resumed pose
      manifest.frame_index = s.resume_from->manifest.frame_index;
      manifest.t_s = s.resume_from->manifest.t_s;
      manifest.last_T_w_c = s.resume_from->manifest.last_T_w_c;
    }
    manifest.source = s.source_name;
    // Tracking goes on while mapping waits (a starved CPU, a busy mapper): new poses are worth
    // a snapshot on their own, so a kill loses at most one period of them.
    if (!force && version == s.snapshot_version && manifest.frame_index == s.snapshot_frame) {
      return true;
    }
    trajectory = s.trajectory;
  }
  manifest.map_version = version;
  manifest.map_size = static_cast<int64_t>(map->size());
  const auto written = s.store->write(*map, trajectory, manifest);
  if (!written) {
    ++s.errors;
    spdlog::error("snapshot: {}", written.error().to_string());
    return false;
  }
  s.snapshot_version = version;
  s.snapshot_frame = manifest.frame_index;
  spdlog::info("snapshot {} ({} Gaussians, {} poses)", written->string(), map->size(),
               trajectory.size());
  return true;
}

void reload_config(Daemon::State& s) {
  s.notifier.reloading();
  if (s.options.config_path.empty()) {
    spdlog::info("SIGHUP: no --config file to reload");
    s.notifier.ready();
    return;
  }
  auto loaded = load_daemon_config_file(s.options.config_path);
  if (!loaded) {
    spdlog::error("SIGHUP: reload failed, keeping the running config: {}",
                  loaded.error().to_string());
    s.notifier.ready();
    return;
  }
  DaemonConfig next = std::move(loaded).value();
  next.source.spec = s.config.source.spec;  // command-line overrides survive a reload
  if (!s.options.log_level_override.empty()) next.logging.level = s.options.log_level_override;
  // Only the keys the main thread alone reads change; the pipeline thread reads the rest.
  DaemonConfig applied = s.config;
  applied.logging.level = next.logging.level;
  applied.logging.status_period_s = next.logging.status_period_s;
  applied.publish.map_period_s = next.publish.map_period_s;
  applied.snapshots.period_s = next.snapshots.period_s;
  applied.snapshots.keep = next.snapshots.keep;
  if (format_daemon_config(applied) != format_daemon_config(next)) {
    spdlog::warn(
        "SIGHUP: changes to keys other than logging.level, logging.status_period_s, "
        "publish.map_period_s, snapshots.period_s and snapshots.keep need a restart");
  }
  s.config.logging.level = applied.logging.level;
  s.config.logging.status_period_s = applied.logging.status_period_s;
  s.config.publish.map_period_s = applied.publish.map_period_s;
  s.config.snapshots.period_s = applied.snapshots.period_s;
  s.config.snapshots.keep = applied.snapshots.keep;
  spdlog::set_level(spdlog::level::from_str(applied.logging.level));
  s.store = std::make_unique<SnapshotStore>(applied.snapshots.state_dir, applied.snapshots.keep);
  const auto now = DaemonClock::now();
  s.next_status = now + period_ms(applied.logging.status_period_s);
  s.next_map = now + period_ms(applied.publish.map_period_s);
  s.next_snapshot = now + period_ms(applied.snapshots.period_s);
  spdlog::info("SIGHUP: reloaded {}", s.options.config_path.string());
  s.notifier.ready();
}

DaemonClock::time_point run_due_tasks(Daemon::State& s, DaemonClock::time_point now) {
  if (now >= s.next_heap_release) {
    release_free_heap();
    s.next_heap_release = now + period_ms(kHeapReleasePeriodS);
  }
  if (s.status_now.exchange(false) || now >= s.next_status) {
    publish_status(s);
    s.next_status = now + period_ms(s.config.logging.status_period_s);
  }
  if (now >= s.next_map) {
    publish_map(s);
    s.next_map = now + period_ms(s.config.publish.map_period_s);
  }
  DaemonClock::time_point next = std::min({s.next_status, s.next_map, s.next_heap_release});
  if (s.config.snapshots.period_s > 0.0) {
    if (now >= s.next_snapshot) {
      if (s.next_snapshot != DaemonClock::time_point{}) write_snapshot(s, /*force=*/false);
      s.next_snapshot = now + period_ms(s.config.snapshots.period_s);
    }
    next = std::min(next, s.next_snapshot);
  }
  const auto watchdog = s.notifier.watchdog_timeout();
  if (watchdog.count() > 0) {
    if (now >= s.next_watchdog) {
      feed_watchdog(s, now);
      s.next_watchdog = now + std::chrono::duration_cast<DaemonClock::duration>(watchdog) /
                                  kWatchdogFeedsPerTimeout;
    }
    next = std::min(next, s.next_watchdog);
  }
  return next;
}

}  // namespace splatmap
