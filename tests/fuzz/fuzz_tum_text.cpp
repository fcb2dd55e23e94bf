// libFuzzer harness: TUM text files (rgb.txt / depth.txt lists, associations, groundtruth.txt
// and trajectories) and camera.yaml, plus the camera intrinsics/extrinsics strings.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/trajectory/trajectory.hpp"
#include "drivers/camera/camera_config.hpp"
#include "drivers/dataset/tum_camera.hpp"
#include "drivers/dataset/tum_index.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)splatmap::parse_tum_list(text);
  (void)splatmap::parse_tum_associations(text);
  (void)splatmap::parse_tum_trajectory(text);
  (void)splatmap::parse_camera_yaml(text);
  (void)splatmap::parse_intrinsics(text, 640, 480, "camera.color_intrinsics");
  (void)splatmap::parse_extrinsics(text, "camera.depth_to_color");
  return 0;
}
