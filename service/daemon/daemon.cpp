#include "service/daemon/daemon.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <ctime>

#include "service/bus/lcmlog_source.hpp"
#include "service/daemon/daemon_state.hpp"

namespace splatmap {
namespace {

using std::chrono::duration_cast;

sigset_t daemon_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) sigaddset(&set, sig);
  return set;
}

/// Opens one bus; a failure stops the daemon only when the bus is required.
/// A bus that feeds the pipeline (masking.semantic: bus) is required whatever `required` says.
template <class Bus, class Config, class... Inputs>
bool open_bus(const char* name, const Config& config, std::unique_ptr<Bus>& out,
              Inputs*... inputs) {
  if (!config.enabled) {
    spdlog::info("{}: disabled in config", name);
    return true;
  }
  auto bus = Bus::open(config, inputs...);
  if (bus) {
    out = std::move(bus).value();
    return true;
  }
  const bool feeds = ((inputs != nullptr) || ... || false);
  if (config.required || feeds) {
    spdlog::error(
        "{}: cannot start: {} (required: {})", name, bus.error().to_string(),
        feeds ? "pipeline.masking.semantic is bus" : fmt::format("bus.{}.required is true", name));
    return false;
  }
  spdlog::warn("{}: cannot start: {}; running without it", name, bus.error().to_string());
  return true;
}

void append_pose(Trajectory& trajectory, const FrameResult& r) {
  if (trajectory.size() >= kMaxTrajectoryPoses) {
    trajectory.erase(trajectory.begin(), trajectory.begin() + kMaxTrajectoryPoses / 2);
  }
  trajectory.push_back({r.t_s, r.T_w_c});
}

/// Tracking-thread callback: bookkeeping under the lock, then the pose to the publisher.
void on_frame(Daemon::State& s, const FrameResult& r) {
  std::optional<TrackingState> previous;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.last) previous = s.last->state;
    s.last = r;
    ++s.frames_tracked;
    s.keyframes += r.is_keyframe ? 1 : 0;
    s.lost_frames += r.state == TrackingState::kLost ? 1 : 0;
    s.masked_fraction = r.masked_fraction;
    if (std::isfinite(r.prior_iou)) {
      s.mask_iou_sum += r.prior_iou;
      ++s.mask_iou_frames;
    }
    s.prior_failures += r.prior_failed ? 1 : 0;
    append_pose(s.trajectory, r);
  }
  s.watchdog.progress();
  s.publisher->pose(bus::PoseMessage{r.index, r.t_s, r.T_w_c, r.state});
  if (r.prior_failed && !s.prior_error_logged.exchange(true)) {
    spdlog::warn(
        "masking.semantic {} failed on frame {}: its pixels are all used as static "
        "(further failures are counted on the status topic as prior_failures)",
        s.config.pipeline.masking.semantic, r.index);
  }
  const bool lost = r.state == TrackingState::kLost;
  if (r.state == TrackingState::kNewSegment) {
    spdlog::warn(
        "tracking lost for over tracking.reinit_after_s: map segment {} starts at frame "
        "{} from the last good pose (the previous map is kept for relocalisation)",
        r.segment, r.index);
  } else if (previous && lost != (*previous == TrackingState::kLost)) {
    spdlog::info("tracking {} at frame {} (inlier ratio {:.2f}, coverage {:.2f}, segment {})",
                 tracking_state_name(r.state), r.index, r.quality.inlier_ratio, r.quality.coverage,
                 r.segment);
  }
}

/// Capture-thread callback: the first skip of each kind is logged, every one is counted.
void on_skip(Daemon::State& s, int64_t frame_number, const Error& e) {
  s.watchdog.progress();  // the pipeline is alive; the data is bad (counted, not a stall)
  if (!s.skip_logged[static_cast<size_t>(e.code)].exchange(true)) {
    spdlog::warn("skipping bad frame {}: {} (further {} frames are counted on the status topic)",
                 frame_number, e.to_string(), error_code_name(e.code));
  }
}

/// Mapping thread: the memory cap's counts for the status; the first compaction is logged.
void on_mapped(Daemon::State& s, const MappingResult& m) {
  const std::lock_guard<std::mutex> lock(s.mutex);
  s.map_cap = m.cap;
  s.throttled += m.throttled;
  s.breaker_trips += m.breaker_tripped ? 1 : 0;
  s.map_memory = m.memory;
  for (const CompactionRun& c : m.compactions) {
    const auto level = s.compactions++ == 0 ? spdlog::level::info : spdlog::level::debug;
    spdlog::log(level, "map compaction: {} -> {} Gaussians in {:.0f} ms (cap {}, method {})",
                c.report.input, c.report.output, c.time_ms, m.cap,
                compaction_method_name(s.config.pipeline.compaction.method));
  }
}

/// Pipeline thread, once a finite source has ended (on_source_end exit or idle): the final
/// refinement over every keyframe held (SlamPipeline::final_refine), on both sides' threads,
/// before the final map is published and saved. SIGTERM ends it within one step.
void final_refine(Daemon::State& s) {
  SlamPipeline& pipeline = *s.pipeline;  // only this thread replaces it
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.source_state = "refining";
  }
  s.status_now = true;
  pthread_kill(s.main_thread, SIGUSR1);  // the main loop publishes the new state now
  const PipelineConfig& c = s.config.pipeline;
  spdlog::info("source ended: refining the map over {} keyframes (at most {:.0f} s)",
               pipeline.kept_keyframes(), c.mapping.final_refine_budget_ms / 1000.0);
  ThreadPool both_sides(c.tracking_threads + c.mapping_threads);  // tracking has stopped
  const FinalRefineResult r =
      final_refine_on(both_sides, s.pools, pipeline, s.stop, -1, [&s] { s.watchdog.progress(); });
  spdlog::info("final refinement: {} iterations in {:.1f} s", r.iterations, r.seconds);
}

/// One pass over a source with a fresh pipeline (the first pass may resume a snapshot).
void run_pass(Daemon::State& s, std::unique_ptr<FrameSource> source, bool first) {
  std::unique_ptr<SemanticPrior> prior;
  if (s.masks) {
    const bus::DdsConfig& d = s.config.dds;
    prior = std::make_unique<bus::BusMaskPrior>(*s.masks, d.mask_max_dt_ms / 1000.0,
                                                d.mask_wait_ms / 1000.0);
  }
  auto pipeline =
      std::make_unique<SlamPipeline>(s.config.pipeline, s.pools.executors(), std::move(prior));
  if (first && s.resume_from) {
    const LoadedSnapshot& snap = *s.resume_from;
    pipeline->resume(snap.map, snap.manifest.last_T_w_c, snap.manifest.t_s);
  }
  SlamRunner runner(*pipeline, *source, s.config.runner);
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.source = source.get();
    if (s.pipeline) {  // versions continue from the previous pass's
      int64_t previous = 0;
      s.pipeline->map_snapshot(&previous);
      s.version_base += previous;
    }
    s.pipeline = std::move(pipeline);
    s.runner = &runner;
    s.map_cap = s.config.pipeline.map_budget.max_gaussians;  // until the mapper reports one
    s.source_state = "streaming";
  }
  const RunnerStats stats = runner.run(
      s.stop, [&](const FrameResult& r, const ProcessedFrame&) { on_frame(s, r); },
      [&](const MappingResult& m) { on_mapped(s, m); },
      [&](int64_t n, const Error& e) { on_skip(s, n, e); });
  if (!s.stop && !stats.stopped && s.config.on_source_end != OnSourceEnd::kLoop) {
    final_refine(s);
  }
  const std::lock_guard<std::mutex> lock(s.mutex);
  s.runner = nullptr;
  s.source = nullptr;
  s.finished.frames_read += stats.frames_read;
  s.finished.frames_skipped += stats.frames_skipped;
  s.finished.frames_dropped += stats.frames_dropped;
  s.finished.keyframes_dropped += stats.keyframes_dropped;
}

void pipeline_loop(Daemon::State& s) {
  std::unique_ptr<FrameSource> source = std::move(s.first_source);
  for (bool first = true; source; first = false) {
    run_pass(s, std::move(source), first);
    if (s.stop || s.config.on_source_end != OnSourceEnd::kLoop) break;
    spdlog::info("source ended; on_source_end is loop: replaying with a fresh map");
    auto again = bus::open_any_source(s.config.source);
    if (!again) {
      spdlog::error("source: cannot reopen for the next loop: {}", again.error().to_string());
      s.pipeline_failed = true;
      break;
    }
    source = std::move(again).value();
  }
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.source_state = s.pipeline_failed ? "error" : s.stop ? "stopped" : "ended";
  }
  s.pipeline_done = true;
  pthread_kill(s.main_thread, SIGUSR1);  // wakes the main loop
}

/// Opens buses, store, source and resume snapshot; returns an exit code on failure.
std::optional<int> start(Daemon::State& s) {
  s.store = std::make_unique<SnapshotStore>(s.config.snapshots.state_dir, s.config.snapshots.keep);
  if (s.options.resume) {
    auto snap = s.store->load_latest();
    if (snap && snap->map.empty()) {
      spdlog::warn("--resume: {} holds an empty map; starting a new map", snap->dir.string());
    } else if (snap) {
      spdlog::info("resuming from {} (map {} Gaussians, frame {})", snap->dir.string(),
                   snap->map.size(), snap->manifest.frame_index);
      s.trajectory = snap->trajectory;
      s.resume_from = std::move(snap).value();
    } else {
      spdlog::warn("--resume: no snapshot to resume from ({}); starting a new map",
                   snap.error().to_string());
    }
  }
  // A model file that does not load is a bad config: say so now, not at the first frame.
  const MaskingConfig& masking = s.config.pipeline.masking;
  if (masking.enabled && masking.semantic_source() == SemanticSource::kBus) {
    s.masks = std::make_unique<bus::MaskInbox>(s.config.dds.mask_queue);
  } else if (const auto prior = make_semantic_prior(masking); !prior) {
    spdlog::error("bad config: {}", prior.error().detail);
    return kExitConfig;
  }
  auto source = bus::open_any_source(s.config.source);
  if (!source) {
    const bool config_error = source.error().code == ErrorCode::kInvalidArgument;
    spdlog::error("source '{}': {}", s.config.source.spec, source.error().to_string());
    return config_error ? kExitConfig : kExitFailure;
  }
  s.first_source = std::move(source).value();
  s.source_name = s.first_source->info().name;
  if (!open_bus("dds", s.config.dds, s.dds, s.masks.get()) ||
      !open_bus("lcm", s.config.lcm, s.lcm)) {
    return kExitFailure;
  }
  std::vector<MessageSink*> sinks;
  if (s.dds) s.sinks.push_back(std::make_unique<BusSink<bus::DdsBus>>("dds", *s.dds));
  if (s.lcm) s.sinks.push_back(std::make_unique<BusSink<bus::LcmBus>>("lcm", *s.lcm));
  for (auto& sink : s.sinks) sinks.push_back(sink.get());
  s.publisher = std::make_unique<Publisher>(
      sinks, s.config.publish.pose_queue, [&s](std::string_view sink, const Error& e) {
        if (!s.bus_error_logged.exchange(true)) {
          spdlog::warn("{}: send failed: {} (further failures are counted on the status topic)",
                       sink, e.to_string());
        }
      });
  return std::nullopt;
}

/// Waits for a signal until `deadline`; returns the signal, or 0 at the deadline.
int wait_signal(const sigset_t& set, DaemonClock::time_point deadline) {
  const auto wait = std::max(deadline - DaemonClock::now(), DaemonClock::duration::zero());
  const auto ns = duration_cast<std::chrono::nanoseconds>(wait).count();
  timespec timeout{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  const int sig = sigtimedwait(&set, nullptr, &timeout);
  return sig > 0 ? sig : 0;  // EAGAIN: deadline; EINTR: another signal, loop again
}

/// Stop: the pipeline maps what is queued, then the final map and snapshot go out. Returns the
/// exit code: a failed final snapshot or a source that failed mid-run is a failure.
int shut_down(Daemon::State& s) {
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.stop = true;
    if (s.source) s.source->interrupt();  // a source waiting for its next frame ends now
  }
  if (s.pipeline_thread.joinable()) s.pipeline_thread.join();
  publish_map(s);
  const bool saved = !s.config.snapshots.on_shutdown || write_snapshot(s, /*force=*/true);
  publish_status(s);
  s.publisher->stop();
  return saved && !s.pipeline_failed ? kExitOk : kExitFailure;
}

}  // namespace

void block_daemon_signals() {
  const sigset_t set = daemon_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

Daemon::State::State(DaemonConfig c, DaemonOptions o)
    : config(std::move(c)),
      options(std::move(o)),
      watchdog(period_ms(config.publish.stall_timeout_s)) {}

Daemon::Daemon(DaemonConfig config, DaemonOptions options)
    : state_(std::make_unique<State>(std::move(config), std::move(options))) {}

Daemon::~Daemon() {
  State& s = *state_;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.stop = true;
    if (s.source) s.source->interrupt();
  }
  if (s.pipeline_thread.joinable()) s.pipeline_thread.join();
}

int Daemon::run() {
  State& s = *state_;
  if (const std::optional<int> failed = start(s)) return *failed;
  s.main_thread = pthread_self();
  s.watchdog.progress();
  s.pipeline_thread = std::thread([&s] { pipeline_loop(s); });
  s.notifier.ready();
  spdlog::info("ready: source {}, dds {}, lcm {}, state dir {}", s.source_name,
               s.dds ? "on" : "off", s.lcm ? "on" : "off", s.config.snapshots.state_dir);
  const sigset_t set = daemon_signals();
  DaemonClock::time_point next = run_due_tasks(s, DaemonClock::now());
  for (;;) {
    const int sig = wait_signal(set, next);
    if (sig == SIGTERM || sig == SIGINT) {
      spdlog::info("{}: stopping", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (sig == SIGHUP) reload_config(s);
    if (sig == SIGUSR1 && s.pipeline_done) {
      if (s.pipeline_failed) break;
      if (s.config.on_source_end != OnSourceEnd::kIdle) {
        spdlog::info("source ended: stopping (on_source_end: exit)");
        break;
      }
      s.watchdog.set_idle(true);
      {
        const std::lock_guard<std::mutex> lock(s.mutex);
        s.source_state = "idle";
      }
      publish_map(s);  // the final map, latched for late joiners, and on disk
      write_snapshot(s, /*force=*/false);
      spdlog::info("source ended: serving the last map until stopped (on_source_end: idle)");
    }
    next = run_due_tasks(s, DaemonClock::now());
  }
  s.notifier.stopping();
  const int code = shut_down(s);
  spdlog::info("stopped (exit code {})", code);
  return code;
}

}  // namespace splatmap
