#pragma once
// The daemon's LCM side: one lcm::LCM on a configured URL and its channels:
//   SPLATMAP_POSE    splatmap_lcm.pose_t (field-identical to bot_core.pose_t)
//   SPLATMAP_STATUS  splatmap_lcm.status_t
//   SPLATMAP_MAP     splatmap_lcm.map_chunk_t, one message per chunk of a snapshot
// publish_* are safe to call from several threads (one mutex around the LCM object).

#include <cstdint>
#include <memory>
#include <string>

#include "core/common/status.hpp"
#include "service/bus/bus_messages.hpp"

namespace splatmap::bus {

struct LcmConfig {
  bool enabled = true;    ///< publish on LCM
  bool required = false;  ///< false: if LCM cannot start, log it and run without; true: exit
  /// provider URL; the default is LCM's group with ttl=0 (this host only). Tests use memq:// or
  /// file://PATH?mode=w, never udpm
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string pose_channel = "SPLATMAP_POSE";      ///< pose channel ("" = off)
  std::string status_channel = "SPLATMAP_STATUS";  ///< status channel ("" = off)
  std::string map_channel = "SPLATMAP_MAP";        ///< map chunk channel ("" = off)
  int map_chunk_gaussians = 4096;                  ///< Gaussians per map chunk (>= 1)

  /// Errors name the field ("bus.lcm.url must not be empty").
  Status validate() const;
};

class LcmBus {
 public:
  /// Opens the provider; the error names the URL (kIoError).
  static Result<std::unique_ptr<LcmBus>> open(const LcmConfig& config);
  ~LcmBus();
  LcmBus(const LcmBus&) = delete;
  LcmBus& operator=(const LcmBus&) = delete;

  Status publish_pose(const PoseMessage& pose);
  Status publish_status(const StatusMessage& status);
  Status publish_map(const MapMessage& map);

 private:
  struct Impl;
  explicit LcmBus(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace splatmap::bus
