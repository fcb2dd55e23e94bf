#include "service/bus/lcm_bus.hpp"

#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <vector>

#include "core/common/buffers.hpp"
#include "service/bus/lcm_convert.hpp"

namespace splatmap::bus {
namespace {

/// LCM's limit on channel names (LCM_MAX_CHANNEL_NAME_LENGTH in lcm.h).
constexpr size_t kMaxChannelLength = 63;

bool has_known_provider(const std::string& url) {
  for (const char* provider : {"udpm://", "memq://", "file://", "tcpq://"}) {
    if (url.rfind(provider, 0) == 0) return true;
  }
  return false;
}

Status check_channel(const char* field, const std::string& channel) {
  if (channel.size() <= kMaxChannelLength) return std::nullopt;
  return Error{ErrorCode::kInvalidArgument, std::string("bus.lcm.") + field + " must be at most " +
                                                std::to_string(kMaxChannelLength) +
                                                " characters, got " +
                                                std::to_string(channel.size())};
}

}  // namespace

Status LcmConfig::validate() const {
  if (url.empty()) return Error{ErrorCode::kInvalidArgument, "bus.lcm.url must not be empty"};
  if (!has_known_provider(url)) {
    return Error{
        ErrorCode::kInvalidArgument,
        "bus.lcm.url must start with udpm://, memq://, file:// or tcpq://, got '" + url + "'"};
  }
  if (map_chunk_gaussians < 1) {
    return Error{ErrorCode::kInvalidArgument, "bus.lcm.map_chunk_gaussians must be >= 1, got " +
                                                  std::to_string(map_chunk_gaussians)};
  }
  if (auto err = check_channel("pose_channel", pose_channel)) return err;
  if (auto err = check_channel("status_channel", status_channel)) return err;
  return check_channel("map_channel", map_channel);
}

struct LcmBus::Impl {
  explicit Impl(const LcmConfig& c) : config(c), lcm(c.url) {}

  /// Publishes one message on a channel ("" = off); the caller holds `mutex`.
  template <class Message>
  Status publish_locked(const std::string& channel, const Message& msg) {
    // Encoded into a buffer kept across calls (lcm::LCM::publish(channel, &msg) allocates one
    // per message).
    const int size = msg.getEncodedSize();
    reserve_geometric(buffer, static_cast<size_t>(size));
    buffer.resize(static_cast<size_t>(size));
    if (msg.encode(buffer.data(), 0, size) == size &&
        lcm.publish(channel, buffer.data(), static_cast<unsigned int>(size)) == 0) {
      return std::nullopt;
    }
    return Error{ErrorCode::kIoError,
                 "LCM publish on " + channel + " via '" + config.url + "' failed"};
  }

  LcmConfig config;
  lcm::LCM lcm;
  std::mutex mutex;
  std::vector<uint8_t> buffer;  // encoded message, reused (under mutex)
};

LcmBus::LcmBus(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LcmBus::~LcmBus() = default;

Result<std::unique_ptr<LcmBus>> LcmBus::open(const LcmConfig& config) {
  if (auto err = config.validate()) return *err;
  auto impl = std::make_unique<Impl>(config);
  if (!impl->lcm.good()) {
    return Error{ErrorCode::kIoError, "cannot open LCM provider '" + config.url + "'"};
  }
  return std::unique_ptr<LcmBus>(new LcmBus(std::move(impl)));
}

Status LcmBus::publish_pose(const PoseMessage& pose) {
  const std::string& channel = impl_->config.pose_channel;
  if (channel.empty()) return std::nullopt;
  const splatmap_lcm::pose_t msg = to_lcm_pose(pose.t_s, pose.T_w_c);
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->publish_locked(channel, msg);
}

Status LcmBus::publish_status(const StatusMessage& status) {
  const std::string& channel = impl_->config.status_channel;
  if (channel.empty()) return std::nullopt;
  const splatmap_lcm::status_t msg = to_lcm_status(status);
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->publish_locked(channel, msg);
}

Status LcmBus::publish_map(const MapMessage& map) {
  const std::string& channel = impl_->config.map_channel;
  if (channel.empty()) return std::nullopt;
  SPLATMAP_CHECK(map.map != nullptr, "publish_map: null map");
  const int per_chunk = impl_->config.map_chunk_gaussians;
  const int chunks = map_chunk_count(map.map->size(), per_chunk);
  // The lock is taken per chunk, so poses go out between the chunks of a large map (receivers
  // assemble by version, and only the daemon's map thread publishes maps).
  for (int i = 0; i < chunks; ++i) {
    const splatmap_lcm::map_chunk_t msg = to_lcm_map_chunk(map, i, per_chunk);
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    if (auto err = impl_->publish_locked(channel, msg)) return err;
  }
  return std::nullopt;
}

}  // namespace splatmap::bus
