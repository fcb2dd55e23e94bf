#pragma once
// splatmapd's YAML configuration file (DaemonConfig), read by the same field-table machinery as
// the pipeline's (service/config/yaml_fields.hpp). Sections:
//   source:        spec, pacing, tum, replica, synthetic
//   on_source_end: exit | idle | loop
//   runner:        the threads around the pipeline
//   pipeline:      every key of deploy/config/slam.yaml, one level down
//   bus:           dds, lcm
//   snapshots:, publish:, logging:
// Keys absent from a file keep the base value, so a file may list only what it changes.
// deploy/config/splatmapd.yaml is format_daemon_config({}) and a test keeps it so.

#include <array>
#include <concepts>
#include <filesystem>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "core/common/status.hpp"
#include "service/config/pipeline_config_file.hpp"
#include "service/daemon/daemon_config.hpp"

namespace splatmap {

/// The YAML spellings of OnSourceEnd (found by the loader through config_enum_names).
inline constexpr std::array<std::pair<OnSourceEnd, std::string_view>, 3> kOnSourceEndNames = {{
    {OnSourceEnd::kExit, "exit"},
    {OnSourceEnd::kIdle, "idle"},
    {OnSourceEnd::kLoop, "loop"},
}};
constexpr const auto& config_enum_names(OnSourceEnd) { return kOnSourceEndNames; }

/// Fields of DaemonConfig's structs that the file does not hold, each with the reason. The
/// pipeline's kUnlistedConfigFields apply too, under "pipeline.".
inline constexpr std::array<UnlistedConfigField, 4> kUnlistedDaemonConfigFields = {{
    {"source.tum.path", "set by the source spec tum:PATH"},
    {"source.tum.camera",
     "explicit intrinsics from the command line; a file uses source.tum.intrinsics or the "
     "dataset's camera.yaml"},
    {"source.replica.path", "set by the source spec replica:PATH"},
    {"source.synthetic.camera", "the synthetic scene renders with its built-in camera"},
}};

/// Calls v(dotted_name, field, doc) for every field of `c` in file order; the pipeline's fields
/// come from visit_pipeline_config_fields() under "pipeline.". C is DaemonConfig or const
/// DaemonConfig; field types: those of yaml_fields.hpp.
template <class C, class Visitor>
requires std::same_as<std::remove_const_t<C>, DaemonConfig>
void visit_daemon_config_fields(C& c, Visitor&& v) {
  // SourceConfig, drivers/source_factory.hpp
  v("source.spec", c.source.spec, "which source: synthetic, tum:PATH, replica:PATH");
  // PacingConfig, drivers/dataset/paced_source.hpp
  v("source.pacing.real_time", c.source.pacing.real_time,
    "true: deliver frames at their timestamps' spacing; false: as fast as the source reads.");
  v("source.pacing.speed", c.source.pacing.speed,
    "Playback speed in real-time mode (2 = twice as fast as recorded); must be > 0.");
  // TumConfig, drivers/dataset/tum_source.hpp (path, camera: see kUnlistedDaemonConfigFields)
  v("source.tum.max_dt_s", c.source.tum.max_dt_s,
    "Largest |t_rgb - t_depth| when pairing rgb.txt with depth.txt, seconds.");
  v("source.tum.depth_factor", c.source.tum.depth_factor,
    "Depth PNG units per metre; unset: camera.yaml's depth_factor if given, else 5000 (TUM).");
  v("source.tum.intrinsics", c.source.tum.intrinsics,
    "\"auto\": camera.yaml in the folder, else the preset named by a \"freiburg1/2/3\" folder "
    "name; \"fr1\", \"fr2\", \"fr3\": TUM's published intrinsics. Ignored when `camera` is set.");
  v("source.tum.undistort", c.source.tum.undistort,
    "Remove lens distortion (colour bilinear, depth and mask nearest) when the camera has any; "
    "frames then carry the undistorted camera.");
  // ReplicaConfig, drivers/dataset/replica_source.hpp (path: see kUnlistedDaemonConfigFields)
  v("source.replica.rate_hz", c.source.replica.rate_hz,
    "Frame rate used to stamp frames (t = index / rate_hz), Hz.");
  // CameraConfig, drivers/camera/camera_config.hpp
  const auto camera = [&v](const char* name, auto& field, const char* doc) {
    v(std::string("source.camera.") + name, field, doc);
  };
  auto& k = c.source.camera;
  camera("width", k.width, "colour width, px");
  camera("height", k.height, "colour height, px");
  camera("fps", k.fps, "frame rate asked for, Hz");
  camera("color_format", k.color_format, "auto (rgb24, yuyv, mjpg, bgr24 in that order), or one");
  camera("color_device", k.color_device, "V4L2 colour node (v4l2:COLOR overrides)");
  camera("depth_device", k.depth_device, "V4L2 Z16 depth node (v4l2:COLOR,DEPTH overrides)");
  camera("depth_width", k.depth_width, "depth width, px (0 = the colour width)");
  camera("depth_height", k.depth_height, "depth height, px (0 = the colour height)");
  camera("depth_unit_m", k.depth_unit_m, "metres per Z16 unit (RealSense D4xx: 0.001)");
  camera("pair_tolerance_s", k.pair_tolerance_s,
         "largest colour/depth timestamp difference of a pair, s");
  camera("depth_registered", k.depth_registered,
         "depth already in the colour camera's frame (aligned)");
  camera("color_intrinsics", k.color_intrinsics,
         "\"fx,fy,cx,cy\" of the colour camera (\"\" = driver default)");
  camera("depth_intrinsics", k.depth_intrinsics,
         "\"fx,fy,cx,cy\" of the depth camera (unregistered only)");
  camera("depth_to_color", k.depth_to_color,
         "depth camera to colour camera \"tx,ty,tz,qx,qy,qz,qw\" (metres; unregistered only)");
  camera("read_timeout_ms", k.read_timeout_ms, "a stream silent this long counts as stalled, ms");
  camera("reconnect_initial_s", k.reconnect_initial_s,
         "first wait before reopening a vanished device, s");
  camera("reconnect_max_s", k.reconnect_max_s, "the wait doubles up to this, s");
  camera("on_absent", k.on_absent, "device missing at start: exit (error) or retry");
  camera("playback_speed", k.playback_speed,
         "openni2 .oni files: 1 = real time, 2 = twice; 0 = no waiting");
  // SyntheticConfig, drivers/synthetic/synthetic_config.hpp (camera: unlisted)
  const auto synthetic = [&v](const char* name, auto& field, const char* doc) {
    v(std::string("source.synthetic.") + name, field, doc);
  };
  auto& s = c.source.synthetic;
  synthetic("num_frames", s.num_frames, "frames delivered before kEnd");
  synthetic("first_frame", s.first_frame,
            "index of the first frame delivered (e.g. to continue a stopped run)");
  synthetic("rate_hz", s.rate_hz, "frame rate, Hz; frame i has t_s = i / rate_hz");
  synthetic("seed", s.seed, "seed of textures, colours and noise (same seed = same bytes)");
  synthetic("num_threads", s.num_threads, "threads used to render one frame (parallel_for)");
  synthetic("moving_object", s.moving_object,
            "add a person-sized box walking across the room; mask = 255 on it");
  synthetic("person_approach", s.person_approach,
            "with moving_object: the person walks up to the camera instead and fills most of the "
            "view (t 1-9 s)");
  synthetic("depth_noise", s.depth_noise,
            "Kinect-like sensor model: axial noise, holes, colour noise");
  synthetic("quantize_disparity", s.quantize_disparity,
            "with depth_noise: round depth to disparity steps");
  synthetic("disparity_baseline_m", s.disparity_baseline_m,
            "projector-camera baseline for quantisation, metres");
  synthetic("disparity_step_px", s.disparity_step_px, "disparity quantum, pixels (Kinect v1: 1/8)");
  synthetic("max_range_m", s.max_range_m,
            "with depth_noise: depth beyond this is invalid (0), metres");
  synthetic("edge_jump_rel", s.edge_jump_rel,
            "with depth_noise: hole where a 4-neighbour's depth differs by more than this "
            "fraction of the depth (discontinuity)");
  synthetic("grazing_cos_min", s.grazing_cos_min,
            "with depth_noise: hole where |cos(ray, normal)| < this");
  synthetic("dropout_blobs", s.dropout_blobs, "with depth_noise: random round holes per frame");
  synthetic("dropout_radius_px", s.dropout_radius_px,
            "with depth_noise: largest dropout radius, pixels (>= 1)");
  synthetic("color_noise_sigma", s.color_noise_sigma,
            "with depth_noise: colour noise std-dev, 8-bit levels");
  // DaemonConfig, service/daemon/daemon_config.hpp
  v("on_source_end", c.on_source_end,
    "what to do at the end of a finite source: exit, idle or loop");
  // RunnerConfig, service/runtime/slam_runner.hpp
  v("runner.async_mapping", c.runner.async_mapping,
    "mapping on its own thread (false: in turn, deterministic)");
  v("runner.drop_frames", c.runner.drop_frames,
    "live source: drop the oldest queued frame instead of waiting");
  v("runner.frame_queue", c.runner.frame_queue, "capture -> tracking queue capacity (>= 1)");
  v("runner.keyframe_queue", c.runner.keyframe_queue,
    "tracking -> mapping queue capacity (>= 1); oldest dropped");
  v("runner.max_frames", c.runner.max_frames, "stop after this many frames read (-1 = all)");
  // PipelineConfig, core/pipeline/slam_pipeline.hpp
  visit_pipeline_config_fields(c.pipeline,
                               [&v](std::string_view name, auto& field, const char* doc) {
                                 v(std::string("pipeline.").append(name), field, doc);
                               });
  // bus::DdsConfig, service/bus/dds_bus.hpp
  v("bus.dds.enabled", c.dds.enabled,
    "publish on Cyclone DDS (CYCLONEDDS_URI selects the network)");
  v("bus.dds.required", c.dds.required,
    "false: if DDS cannot start, log it and run without; true: exit");
  v("bus.dds.domain_id", c.dds.domain_id, "DDS domain (ROS_DOMAIN_ID)");
  v("bus.dds.pose_topic", c.dds.pose_topic, "PoseStamped topic (\"\" = off)");
  v("bus.dds.tf_topic", c.dds.tf_topic, "TFMessage topic (\"\" = off)");
  v("bus.dds.map_points_topic", c.dds.map_points_topic, "PointCloud2 topic (\"\" = off)");
  v("bus.dds.status_topic", c.dds.status_topic, "status topic (\"\" = off)");
  v("bus.dds.snapshot_topic", c.dds.snapshot_topic, "snapshot topic (\"\" = off)");
  v("bus.dds.map_frame", c.dds.map_frame, "frame id of poses and maps");
  v("bus.dds.camera_frame", c.dds.camera_frame, "child frame id of the tf");
  v("bus.dds.pose_reliable", c.dds.pose_reliable,
    "RELIABLE pose writer (matches reliable and best-effort readers)");
  v("bus.dds.pose_history", c.dds.pose_history, "KEEP_LAST depth of the pose writer (>= 1)");
  v("bus.dds.snapshot_chunk_gaussians", c.dds.snapshot_chunk_gaussians,
    "Gaussians per snapshot chunk (>= 1)");
  v("bus.dds.mask_topic", c.dds.mask_topic, "Image masks read for semantic bus");
  v("bus.dds.mask_queue", c.dds.mask_queue, "masks kept for matching to frames (>= 1)");
  v("bus.dds.mask_max_dt_ms", c.dds.mask_max_dt_ms, "mask-to-frame stamp tolerance, ms, (0, 1000]");
  v("bus.dds.mask_wait_ms", c.dds.mask_wait_ms,
    "longest wait of tracking for a mask, ms, [0, 10000]");
  // bus::LcmConfig, service/bus/lcm_bus.hpp
  v("bus.lcm.enabled", c.lcm.enabled, "publish on LCM");
  v("bus.lcm.required", c.lcm.required,
    "false: if LCM cannot start, log it and run without; true: exit");
  v("bus.lcm.url", c.lcm.url,
    "provider URL; the default is LCM's group with ttl=0 (this host only). Tests use memq:// or "
    "file://PATH?mode=w, never udpm");
  v("bus.lcm.pose_channel", c.lcm.pose_channel, "pose channel (\"\" = off)");
  v("bus.lcm.status_channel", c.lcm.status_channel, "status channel (\"\" = off)");
  v("bus.lcm.map_channel", c.lcm.map_channel, "map chunk channel (\"\" = off)");
  v("bus.lcm.map_chunk_gaussians", c.lcm.map_chunk_gaussians, "Gaussians per map chunk (>= 1)");
  // SnapshotConfig, service/daemon/snapshot_store.hpp
  v("snapshots.state_dir", c.snapshots.state_dir, "snapshots go to <state_dir>/snapshots");
  v("snapshots.period_s", c.snapshots.period_s,
    "seconds between periodic snapshots; <= 0 = only on shutdown");
  v("snapshots.keep", c.snapshots.keep, "snapshots kept on disk (>= 1)");
  v("snapshots.on_shutdown", c.snapshots.on_shutdown, "write one when the daemon stops");
  // PublishConfig, service/daemon/daemon_config.hpp
  v("publish.pose_queue", c.publish.pose_queue,
    "poses waiting for the publisher (>= 1); oldest dropped");
  v("publish.map_period_s", c.publish.map_period_s, "seconds between map publications (> 0)");
  v("publish.stall_timeout_s", c.publish.stall_timeout_s,
    "watchdog not fed after this long without a frame (> 0)");
  // LoggingConfig, service/daemon/daemon_config.hpp
  v("logging.level", c.logging.level, "trace, debug, info, warn, error");
  v("logging.sink", c.logging.sink,
    "auto (journald under systemd, else console), console, journald");
  v("logging.status_period_s", c.logging.status_period_s,
    "seconds between status lines and status messages (> 0)");
}

/// Parses YAML text over `base` (keys present replace base's values), then validates. Errors:
/// kParseError for syntax, unknown, duplicate and mistyped keys ("runner.frame_queue: expected
/// an integer, got 'two'"); DaemonConfig::validate()'s kInvalidArgument as is.
Result<DaemonConfig> parse_daemon_config(const std::string& yaml_text, DaemonConfig base = {});

/// Reads and parses a file over the defaults; every error names the path.
Result<DaemonConfig> load_daemon_config_file(const std::filesystem::path& path);

/// YAML text of every field with its value and doc comment;
/// parse_daemon_config(format_daemon_config(c)) gives c back exactly.
std::string format_daemon_config(const DaemonConfig& config);

}  // namespace splatmap
