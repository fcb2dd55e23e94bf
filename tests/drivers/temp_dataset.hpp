#pragma once
// Small TUM-layout folders written in code for the dataset-source tests.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "drivers/dataset/tum_source.hpp"

namespace splatmap::test {

/// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string name = std::string("splatmap_") + (info ? info->name() : "test") + "_" +
                             std::to_string(::getpid()) + "_" + std::to_string(counter++);
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::vector<char> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// Keeps the first half of a file, as an interrupted copy would.
inline void truncate_file(const std::filesystem::path& path) {
  std::vector<char> bytes = read_bytes(path);
  bytes.resize(bytes.size() / 2);
  write_bytes(path, bytes);
}

// Sizes and values of the generated frames.
constexpr int kWidth = 32;
constexpr int kHeight = 24;
constexpr double kDepthFactor = 5000.0;     // units per metre in the generated depth PNGs
constexpr double kFramePeriodS = 1.0 / 30;  // spacing of generated timestamps

/// Colour of frame i as written (B, G, R order of cv::imwrite).
inline cv::Scalar frame_bgr(int i) { return cv::Scalar(10 + i, 100, 200 - i); }
/// Depth of frame i, metres.
inline double frame_depth_m(int i) { return 1.0 + 0.25 * i; }
inline double frame_time_s(int i) { return 100.0 + i * kFramePeriodS; }
inline std::string rgb_name(int i, const std::string& ext) {
  return "rgb/" + std::to_string(i) + ext;
}
inline std::string depth_name(int i) { return "depth/" + std::to_string(i) + ".png"; }

inline void write_color(const std::filesystem::path& path, int i,
                        cv::Size size = {kWidth, kHeight}) {
  std::filesystem::create_directories(path.parent_path());
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(size, CV_8UC3, frame_bgr(i))));
}

inline void write_depth(const std::filesystem::path& path, int i) {
  std::filesystem::create_directories(path.parent_path());
  const cv::Mat depth(kHeight, kWidth, CV_16UC1, cv::Scalar(frame_depth_m(i) * kDepthFactor));
  ASSERT_TRUE(cv::imwrite(path.string(), depth));
}

inline std::string camera_yaml(const std::string& extra = "") {
  return "width: " + std::to_string(kWidth) + "\nheight: " + std::to_string(kHeight) +
         "\nfx: 30.0\nfy: 31.0\ncx: 15.5\ncy: 11.5\n" + extra;
}

/// A TUM folder with n good frames (colour extension `ext`), camera.yaml and associations.txt.
inline void make_tum_folder(const std::filesystem::path& root, int n,
                            const std::string& ext = ".png") {
  write_text(root / "camera.yaml", camera_yaml());
  std::string assoc;
  for (int i = 0; i < n; ++i) {
    write_color(root / rgb_name(i, ext), i);
    write_depth(root / depth_name(i), i);
    char line[256];
    std::snprintf(line, sizeof(line), "%.6f %s %.6f %s\n", frame_time_s(i),
                  rgb_name(i, ext).c_str(), frame_time_s(i), depth_name(i).c_str());
    assoc += line;
  }
  write_text(root / "associations.txt", assoc);
}

/// Opens a TUM folder; a failure to open is a test failure (returns null).
inline std::unique_ptr<TumSource> open_tum(const std::filesystem::path& root,
                                           TumConfig config = {}) {
  config.path = root;
  auto src = TumSource::open(config);
  if (!src) ADD_FAILURE() << src.error().to_string();
  return src ? std::move(*src) : nullptr;
}

}  // namespace splatmap::test
