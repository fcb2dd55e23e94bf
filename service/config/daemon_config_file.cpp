#include "service/config/daemon_config_file.hpp"

#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

constexpr std::string_view kFileHeader =
    "# splatmapd configuration (DaemonConfig, service/daemon/daemon_config.hpp).\n"
    "# Written by format_daemon_config() (service/config/daemon_config_file.hpp). Keys that a\n"
    "# file leaves out keep their defaults, so a file may list only the values it changes.\n"
    "# Strings are double-quoted; source.tum.depth_factor: null means unset.\n";

constexpr auto kVisit = [](auto& config, auto&& v) { visit_daemon_config_fields(config, v); };

const ConfigKeys& daemon_keys() {
  static const ConfigKeys keys = config_keys<DaemonConfig>(
      kVisit, std::array{UnlistedConfigFields{"", kUnlistedDaemonConfigFields},
                         UnlistedConfigFields{"pipeline.", kUnlistedConfigFields}});
  return keys;
}

}  // namespace

Result<DaemonConfig> parse_daemon_config(const std::string& yaml_text, DaemonConfig base) {
  if (Status s = parse_config_fields(yaml_text, daemon_keys(), kVisit, base)) return *s;
  if (Status s = base.validate()) return *s;
  return base;
}

Result<DaemonConfig> load_daemon_config_file(const std::filesystem::path& path) {
  Result<std::string> text = read_file_text(path);  // its errors name the path
  if (!text) return text.error();
  Result<DaemonConfig> config = parse_daemon_config(*text);
  if (!config) return Error{config.error().code, path.string() + ": " + config.error().detail};
  return config;
}

std::string format_daemon_config(const DaemonConfig& config) {
  return format_config_fields(kFileHeader, kVisit, config);
}

}  // namespace splatmap
