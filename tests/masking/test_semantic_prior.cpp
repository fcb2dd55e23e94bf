// Built-in semantic priors (semantic_prior.hpp): an ONNX model through OpenCV DNN, loaded from a
// tiny model the test writes with the `onnx` package of the interop venv (SPLATMAP_PYTHON), and
// the HOG people detector; the config errors name the field.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/masking/semantic_prior.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "tests/mapping/mapping_fixtures.hpp"
#include "tests/support/pooled_pipeline.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

// dynamic probability = sigmoid(20 (R - 0.5)): "red pixels are people". One 1x1 convolution.
constexpr const char* kMakeModel = R"(
import sys, numpy as np, onnx
from onnx import helper, TensorProto, numpy_helper
w = numpy_helper.from_array(np.array([20, 0, 0], np.float32).reshape(1, 3, 1, 1), 'w')
b = numpy_helper.from_array(np.array([-10], np.float32), 'b')
g = helper.make_graph(
    [helper.make_node('Conv', ['rgb', 'w', 'b'], ['logit'], kernel_shape=[1, 1]),
     helper.make_node('Sigmoid', ['logit'], ['dynamic'])],
    'red_is_dynamic',
    [helper.make_tensor_value_info('rgb', TensorProto.FLOAT, [1, 3, 'h', 'w'])],
    [helper.make_tensor_value_info('dynamic', TensorProto.FLOAT, [1, 1, 'h', 'w'])],
    [w, b])
m = helper.make_model(g, opset_imports=[helper.make_opsetid('', 11)])
m.ir_version = 7
onnx.checker.check_model(m)
onnx.save(m, sys.argv[1])
)";

fs::path make_model(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path script = dir / "make_model.py";
  std::ofstream(script) << kMakeModel;
  const fs::path model = dir / "red_is_dynamic.onnx";
  const std::string cmd =
      std::string(SPLATMAP_PYTHON) + " " + script.string() + " " + model.string();
  EXPECT_EQ(std::system(cmd.c_str()), 0)
      << cmd << " failed: the interop venv needs `onnx` (deploy/install-deps.sh installs it)";
  return model;
}

TEST(SemanticPrior, OnnxModelMasksWhatItSegments) {
  const fs::path dir = fs::temp_directory_path() / "splatmap_test_onnx_prior";
  const fs::path model = make_model(dir);
  ASSERT_TRUE(fs::exists(model));
  MaskingConfig config;
  config.semantic = "onnx:" + model.string();
  ASSERT_FALSE(config.validate().has_value());
  Result<std::unique_ptr<SemanticPrior>> prior = make_semantic_prior(config);
  ASSERT_TRUE(prior.ok()) << (prior.ok() ? "" : prior.error().to_string());
  ASSERT_TRUE(*prior);
  ProcessedFrame f = test::trajectory_keyframe(0, 0.0).frame;
  f.rgb.setTo(cv::Scalar(0.2, 0.3, 0.3));
  const cv::Rect person(50, 30, 20, 40);
  f.rgb(person).setTo(cv::Scalar(0.9, 0.1, 0.1));
  cv::Mat mask;
  ASSERT_FALSE((*prior)->compute(f, mask).has_value());
  ASSERT_EQ(mask.size(), f.rgb.size());
  EXPECT_EQ(cv::countNonZero(mask < 0.5f), person.area());
  EXPECT_EQ(cv::countNonZero(mask(person) < 0.5f), person.area());

  // Through the pipeline: tracking gets it dilated (M'_sem), IoU against the frame's own mask.
  PipelineConfig pc;
  pc.processing.width = 160;
  pc.masking = config;
  pc.masking.dilation_px = 0;
  test::PooledPipeline pipeline(pc);
  RgbdFrame raw = to_rgbd_frame(f);
  raw.mask = cv::Mat::zeros(raw.rgb.size(), CV_8UC1);
  raw.mask(person).setTo(255);
  const FrameResult r = pipeline.track(raw);
  EXPECT_NEAR(r.prior_iou, 1.0, 1e-9);
  EXPECT_NEAR(r.masked_fraction, person.area() / (160.0 * 120.0), 1e-6);
  fs::remove_all(dir);
}

TEST(SemanticPrior, BadModelFileIsAClearError) {
  const fs::path bad = fs::temp_directory_path() / "splatmap_test_not_a_model.onnx";
  std::ofstream(bad) << "not a model";
  MaskingConfig config;
  config.semantic = "onnx:" + bad.string();
  const Result<std::unique_ptr<SemanticPrior>> prior = make_semantic_prior(config);
  ASSERT_FALSE(prior.ok());
  EXPECT_NE(prior.error().detail.find("masking.semantic"), std::string::npos);
  EXPECT_NE(prior.error().detail.find(bad.string()), std::string::npos);
  fs::remove(bad);
  config.semantic = "onnx:";
  ASSERT_TRUE(config.validate().has_value());
  EXPECT_NE(config.validate()->detail.find("masking.semantic"), std::string::npos);
  config.semantic = "bus";  // valid, but only the daemon reads the bus
  EXPECT_EQ(config.validate(), std::nullopt);
  const Result<std::unique_ptr<SemanticPrior>> offline = make_semantic_prior(config);
  ASSERT_FALSE(offline.ok());
  EXPECT_NE(offline.error().detail.find("only splatmapd"), std::string::npos);
  config.semantic = "yolo";
  ASSERT_TRUE(config.validate().has_value());
  EXPECT_NE(config.validate()->detail.find("'yolo'"), std::string::npos);
}

TEST(SemanticPrior, HogDetectorRunsWithoutAModelFile) {
  MaskingConfig config;
  config.semantic = "hog";
  Result<std::unique_ptr<SemanticPrior>> prior = make_semantic_prior(config);
  ASSERT_TRUE(prior.ok());
  ASSERT_TRUE(*prior);
  EXPECT_STREQ((*prior)->name(), "hog");
  const ProcessedFrame f = test::trajectory_keyframe(0, 0.0).frame;  // no person in the room
  cv::Mat mask;
  ASSERT_FALSE((*prior)->compute(f, mask).has_value());
  ASSERT_EQ(mask.size(), f.rgb.size());
  // No people in the empty room: few or no boxes (HOG is coarse; its IoU on the moving person
  // is measured by tests/bench/bench_masking.py).
  EXPECT_LT(cv::countNonZero(mask < 0.5f), f.rgb.total() / 4);
}

}  // namespace
}  // namespace splatmap
