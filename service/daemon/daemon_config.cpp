#include "service/daemon/daemon_config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>

#include "service/config/yaml_fields.hpp"

namespace splatmap {
namespace {

constexpr std::array<std::string_view, 5> kLogLevels = {"trace", "debug", "info", "warn", "error"};
constexpr std::array<std::string_view, 3> kLogSinks = {"auto", "console", "journald"};

Error invalid(std::string detail) { return Error{ErrorCode::kInvalidArgument, std::move(detail)}; }

/// A section's own error with its YAML section in front ("pacing.speed" -> "source.pacing.speed").
Status in_section(std::string_view section, Status status) {
  if (status && !status->detail.starts_with(section)) status->detail.insert(0, section);
  return status;
}

Status at_least(const char* field, int64_t value, int64_t bound) {
  if (value >= bound) return std::nullopt;
  return invalid(std::string(field) + " must be >= " + std::to_string(bound) + ", got " +
                 std::to_string(value));
}

/// Periods the main loop waits for: below 10 ms it would spin, beyond a day is a typo (and the
/// millisecond conversion must not overflow).
constexpr double kMinPeriodS = 0.01;
constexpr double kMaxPeriodS = 86400.0;

Status period(const char* field, double value) {
  if (value >= kMinPeriodS && value <= kMaxPeriodS) return std::nullopt;
  return invalid(std::string(field) + " must be in [" + number_config_text(kMinPeriodS) + ", " +
                 number_config_text(kMaxPeriodS) + "] seconds, got " + number_config_text(value));
}

/// Source kinds the daemon opens (drivers/source_factory.hpp and service/bus/lcmlog_source.hpp).
/// Cameras (drivers/camera/camera_factory.hpp): "libcamera:" and "openni2:" may have no argument.
constexpr std::array<std::string_view, 7> kSourceKinds = {
    "synthetic", "tum:", "replica:", "lcmlog:", "v4l2:", "libcamera:", "openni2:"};

template <size_t N>
Status one_of(const char* field, const std::string& value,
              const std::array<std::string_view, N>& allowed) {
  if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return std::nullopt;
  std::string names;
  for (const std::string_view a : allowed) names += (names.empty() ? "" : ", ") + std::string(a);
  return invalid(std::string(field) + " must be one of " + names + ", got " +
                 quoted_config_text(value));
}

/// A source sub-config's error: "tum.max_dt_s ..." or "camera.fx ..." -> "source.tum.camera.fx".
Status in_source(std::string_view kind, Status status) {
  return in_section("source.", in_section(kind, std::move(status)));
}

Status validate_source(const SourceConfig& source) {
  if (source.spec.empty()) return invalid("source.spec must not be empty");
  const bool known = std::any_of(kSourceKinds.begin(), kSourceKinds.end(), [&](std::string_view k) {
    return k.back() == ':' ? source.spec.starts_with(k) : source.spec == k;
  });
  if (!known) {
    return invalid(
        "source.spec must be synthetic, tum:PATH, replica:PATH, lcmlog:FILE, v4l2:COLOR[,DEPTH], "
        "libcamera:[ID] or openni2:[URI], got " +
        quoted_config_text(source.spec));
  }
  if (Status s = in_source("pacing.", source.pacing.validate())) return s;
  // The paths come from the spec ("tum:PATH"); the other fields are checked whichever kind runs.
  TumConfig tum = source.tum;
  if (tum.path.empty()) tum.path = "-";
  if (Status s = in_source("tum.", tum.validate())) return s;
  ReplicaConfig replica = source.replica;
  if (replica.path.empty()) replica.path = "-";
  if (Status s = in_source("replica.", replica.validate())) return s;
  if (Status s = in_source("synthetic.", source.synthetic.validate())) return s;
  return in_section("source.", source.camera.validate());
}

Status validate_runner(const RunnerConfig& runner) {
  if (Status s = at_least("runner.frame_queue", runner.frame_queue, 1)) return s;
  if (Status s = at_least("runner.keyframe_queue", runner.keyframe_queue, 1)) return s;
  return at_least("runner.max_frames", runner.max_frames, -1);
}

Status validate_publish(const PublishConfig& publish) {
  if (Status s = at_least("publish.pose_queue", publish.pose_queue, 1)) return s;
  if (Status s = period("publish.map_period_s", publish.map_period_s)) return s;
  return period("publish.stall_timeout_s", publish.stall_timeout_s);
}

Status validate_logging(const LoggingConfig& logging) {
  if (Status s = one_of("logging.level", logging.level, kLogLevels)) return s;
  if (Status s = one_of("logging.sink", logging.sink, kLogSinks)) return s;
  return period("logging.status_period_s", logging.status_period_s);
}

}  // namespace

Status DaemonConfig::validate() const {
  if (Status s = validate_source(source)) return s;
  if (on_source_end != OnSourceEnd::kExit && on_source_end != OnSourceEnd::kIdle &&
      on_source_end != OnSourceEnd::kLoop) {
    return invalid("on_source_end must be exit, idle or loop");
  }
  if (Status s = validate_runner(runner)) return s;
  if (Status s = in_section("pipeline.", pipeline.validate())) return s;
  if (Status s = dds.validate()) return s;
  if (pipeline.masking.enabled && pipeline.masking.semantic_source() == SemanticSource::kBus &&
      (!dds.enabled || dds.mask_topic.empty())) {
    return invalid(
        "pipeline.masking.semantic bus reads masks on DDS: it needs bus.dds.enabled true and a "
        "bus.dds.mask_topic");
  }
  if (Status s = lcm.validate()) return s;
  if (Status s = snapshots.validate()) return s;
  if (Status s = validate_publish(publish)) return s;
  return validate_logging(logging);
}

}  // namespace splatmap
