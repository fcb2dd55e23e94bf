#include "drivers/source_factory.hpp"

#include "drivers/camera/camera_factory.hpp"
#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap {
namespace {

template <class T>
Result<std::unique_ptr<FrameSource>> upcast(Result<std::unique_ptr<T>> r) {
  if (!r) return r.error();
  return std::unique_ptr<FrameSource>(std::move(r).value());
}

Result<std::unique_ptr<FrameSource>> open_unpaced(const SourceConfig& config) {
  const std::string& spec = config.spec;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string arg = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "synthetic" && arg.empty()) {
    if (auto err = config.synthetic.validate()) return *err;
    return std::unique_ptr<FrameSource>(std::make_unique<SyntheticSource>(config.synthetic));
  }
  if (kind == "v4l2" || kind == "libcamera" || kind == "openni2") {
    return open_camera_source(spec, config.camera);
  }
  if ((kind == "tum" || kind == "replica") && arg.empty()) {
    return Error{ErrorCode::kInvalidArgument,
                 "source '" + spec + "' needs a path: " + kind + ":PATH"};
  }
  if (kind == "tum") {
    TumConfig tum = config.tum;
    tum.path = arg;
    return upcast(TumSource::open(tum));
  }
  if (kind == "replica") {
    ReplicaConfig replica = config.replica;
    replica.path = arg;
    return upcast(ReplicaSource::open(replica));
  }
  return Error{ErrorCode::kInvalidArgument,
               "unknown source '" + spec +
                   "' (expected synthetic, tum:PATH, replica:PATH, v4l2:COLOR[,DEPTH], "
                   "libcamera:[ID] or openni2:[URI])"};
}

}  // namespace

Result<std::unique_ptr<FrameSource>> open_source(const SourceConfig& config) {
  if (auto err = config.pacing.validate()) return *err;
  auto source = open_unpaced(config);
  // A camera paces itself: pacing applies to recordings only.
  const std::string kind = config.spec.substr(0, config.spec.find(':'));
  const bool camera = kind == "v4l2" || kind == "libcamera" || kind == "openni2";
  if (!source || !config.pacing.real_time || camera) return source;
  return std::unique_ptr<FrameSource>(
      std::make_unique<PacedSource>(std::move(source).value(), config.pacing));
}

}  // namespace splatmap
