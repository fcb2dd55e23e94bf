#include "service/config/pipeline_config_file.hpp"

#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

constexpr std::string_view kFileHeader =
    "# splatmap SLAM pipeline configuration (PipelineConfig, core/pipeline/slam_pipeline.hpp).\n"
    "# Written by format_pipeline_config() (service/config/pipeline_config_file.hpp). Keys that a\n"
    "# file leaves out keep their defaults, so a file may list only the values it changes.\n";

constexpr auto kVisit = [](auto& config, auto&& v) { visit_pipeline_config_fields(config, v); };

const ConfigKeys& pipeline_keys() {
  static const ConfigKeys keys = config_keys<PipelineConfig>(
      kVisit, std::array{UnlistedConfigFields{"", kUnlistedConfigFields}});
  return keys;
}

}  // namespace

Result<PipelineConfig> parse_pipeline_config(const std::string& yaml_text, PipelineConfig base) {
  if (Status s = parse_config_fields(yaml_text, pipeline_keys(), kVisit, base)) return *s;
  if (Status s = base.validate()) return *s;
  return base;
}

Result<PipelineConfig> load_pipeline_config_file(const std::filesystem::path& path) {
  Result<std::string> text = read_file_text(path);  // its errors name the path
  if (!text) return text.error();
  Result<PipelineConfig> config = parse_pipeline_config(*text);
  if (!config) return Error{config.error().code, path.string() + ": " + config.error().detail};
  return config;
}

std::string format_pipeline_config(const PipelineConfig& config) {
  return format_config_fields(kFileHeader, kVisit, config);
}

}  // namespace splatmap
