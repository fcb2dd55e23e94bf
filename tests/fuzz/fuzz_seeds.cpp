// Writes the seed corpora of the fuzz harnesses (deploy/fuzz.sh): small valid inputs made by the
// project's own encoders, so the fuzzers start from what the parsers accept.
//   fuzz_seeds OUT   -> OUT/<harness>/seed-N
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/map/gaussian_map.hpp"
#include "core/map/ply_codec.hpp"
#include "service/bus/lcm_convert.hpp"
#include "service/bus/lcmlog_source.hpp"

namespace fs = std::filesystem;
using namespace splatmap;

namespace {

void put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

std::string bytes_of(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

RgbdFrame tiny_frame(int index) {
  RgbdFrame f;
  f.index = index;
  f.t_s = 1.0 + index / 30.0;
  f.rgb = cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 120, 240));
  f.depth_m = cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.5f));
  f.mask = cv::Mat(3, 4, CV_8UC1, cv::Scalar(0));
  f.mask.at<uint8_t>(1, 2) = 255;
  f.camera = PinholeCamera{3.0, 3.0, 1.5, 1.0, 4, 3, {}};
  return f;
}

template <class Msg>
std::string encoded(const Msg& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return bytes_of(buf);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const fs::path out = argv[1];
  GaussianMap map(1);
  map.resize(3);
  for (size_t i = 0; i < map.quats().size(); i += 4) map.quats()[i] = 1.0f;
  put(out / "ply", "seed-1", encode_ply(map));
  put(out / "ply", "seed-0", encode_ply(GaussianMap(0)));

  const RgbdFrame frame = tiny_frame(0);
  auto lcm_frame = bus::to_lcm_frame(frame);
  if (!lcm_frame) return 1;
  put(out / "lcm", "seed-frame", std::string(1, '\0') + encoded(*lcm_frame));
  bus::StatusMessage status;
  status.source = "synthetic";
  put(out / "lcm", "seed-status", std::string(1, '\1') + encoded(bus::to_lcm_status(status)));
  {
    const fs::path log = out / "lcm-log.tmp";
    auto writer = bus::LcmLogWriter::open(log);
    if (!writer) return 1;
    for (int i = 0; i < 2; ++i) (void)(*writer)->write(tiny_frame(i));
    (void)(*writer)->close();
    std::ifstream in(log, std::ios::binary);
    put(out / "lcm", "seed-log",
        std::string(1, '\2') + std::string(std::istreambuf_iterator<char>(in), {}));
    fs::remove(log);
  }

  std::vector<uint8_t> png;
  cv::Mat bgr(8, 8, CV_8UC3, cv::Scalar(30, 60, 90));
  cv::imencode(".png", bgr, png);
  put(out / "image", "seed-color.png", bytes_of(png));
  cv::imencode(".jpg", bgr, png);
  put(out / "image", "seed-color.jpg", bytes_of(png));
  cv::imencode(".png", cv::Mat(8, 8, CV_16UC1, cv::Scalar(5000)), png);
  put(out / "image", "seed-depth.png", bytes_of(png));
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(255)), png);
  put(out / "image", "seed-mask.png", bytes_of(png));

  // fuzz_pixels: format, width - 1, height - 1, stride flags, then the frame.
  std::string yuyv = {0, 7, 5, 0, 0, 0};
  yuyv += std::string(8 * 6 * 2, '\x80');
  put(out / "pixels", "seed-yuyv", yuyv);
  cv::imencode(".jpg", cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)), png);
  put(out / "pixels", "seed-mjpg", std::string{1, 7, 5, 0, 0, 0} + bytes_of(png));
  put(out / "pixels", "seed-rgb-stride",
      std::string{2, 7, 5, 1, 4, 1} + std::string(30 * 6, '\x40'));

  // fuzz_mask_image: width, height, step (little-endian), encoding selector, pixels.
  std::string mask(13, '\0');
  mask[0] = 16, mask[4] = 8, mask[8] = 16, mask[12] = 0;
  mask += std::string(16 * 8, '\0');
  put(out / "mask_image", "seed-mono8", mask);
  return 0;
}
