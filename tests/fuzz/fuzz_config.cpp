// libFuzzer harness: both YAML config loaders (slam.yaml, splatmapd.yaml) and validation.
#include <cstddef>
#include <cstdint>
#include <string>

#include "service/config/daemon_config_file.hpp"
#include "service/config/pipeline_config_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (auto p = splatmap::parse_pipeline_config(text)) (void)p->validate();
  if (auto d = splatmap::parse_daemon_config(text)) (void)d->validate();
  return 0;
}
