#include "core/masking/semantic_prior.hpp"

#include <algorithm>
#include <exception>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <string>
#include <vector>

namespace splatmap {
namespace {

// HOG people detector (64 x 128 window): frames are upscaled so a person about half the image
// tall fills the window; boxes are grown by this fraction on each side (the detector's boxes
// hug the torso and cut off limbs).
constexpr int kHogMinHeightPx = 256;
constexpr double kHogBoxGrow = 0.1;
constexpr double kHogHitThreshold = 0.0;

class HogPrior final : public SemanticPrior {
 public:
  HogPrior() { hog_.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector()); }

  Status compute(const ProcessedFrame& frame, cv::Mat& static_mask) override {
    static_mask.create(frame.height(), frame.width(), CV_32FC1);
    static_mask.setTo(1.0f);
    const double scale = std::max(1.0, static_cast<double>(kHogMinHeightPx) / frame.height());
    frame.gray.convertTo(gray8_, CV_8UC1, 255.0);
    if (scale > 1.0) cv::resize(gray8_, gray8_, cv::Size(), scale, scale, cv::INTER_LINEAR);
    boxes_.clear();
    hog_.detectMultiScale(gray8_, boxes_, kHogHitThreshold, cv::Size(8, 8), cv::Size(16, 16), 1.05,
                          2.0);
    for (const cv::Rect& b : boxes_) {
      const double gx = kHogBoxGrow * b.width;
      const double gy = kHogBoxGrow * b.height;
      cv::Rect r(static_cast<int>((b.x - gx) / scale), static_cast<int>((b.y - gy) / scale),
                 static_cast<int>((b.width + 2 * gx) / scale),
                 static_cast<int>((b.height + 2 * gy) / scale));
      r &= cv::Rect(0, 0, frame.width(), frame.height());
      static_mask(r).setTo(0.0f);
    }
    return std::nullopt;
  }
  const char* name() const override { return "hog"; }

 private:
  cv::HOGDescriptor hog_;
  cv::Mat gray8_;
  std::vector<cv::Rect> boxes_;
};

class OnnxPrior final : public SemanticPrior {
 public:
  OnnxPrior(cv::dnn::Net net, double threshold) : net_(std::move(net)), threshold_(threshold) {}

  Status compute(const ProcessedFrame& frame, cv::Mat& static_mask) override {
    static_mask.create(frame.height(), frame.width(), CV_32FC1);
    static_mask.setTo(1.0f);
    try {
      cv::dnn::blobFromImage(frame.rgb, blob_, 1.0, cv::Size(), cv::Scalar(), false, false, CV_32F);
      net_.setInput(blob_);
      const cv::Mat out = net_.forward();
      // 1 x 1 x h x w or 1 x h x w.
      const bool four = out.dims == 4 && out.size[0] == 1 && out.size[1] == 1;
      const bool three = out.dims == 3 && out.size[0] == 1;
      if (!four && !three) {
        return Error{ErrorCode::kInvalidArgument,
                     "masking.semantic onnx: the model's output must be 1x1xHxW or 1xHxW, got " +
                         std::to_string(out.dims) + " dimensions"};
      }
      const int h = out.size[out.dims - 2];
      const int w = out.size[out.dims - 1];
      const cv::Mat prob(h, w, CV_32FC1, const_cast<float*>(out.ptr<float>()));
      cv::resize(prob, resized_, static_mask.size(), 0, 0, cv::INTER_LINEAR);
      cv::Mat dynamic;
      cv::compare(resized_, threshold_, dynamic, cv::CMP_GT);
      static_mask.setTo(0.0f, dynamic);
    } catch (const cv::Exception& e) {
      return Error{ErrorCode::kInvalidArgument,
                   std::string("masking.semantic onnx: inference failed: ") + e.what()};
    }
    return std::nullopt;
  }
  const char* name() const override { return "onnx"; }

 private:
  cv::dnn::Net net_;
  double threshold_;
  cv::Mat blob_, resized_;
};

}  // namespace

Result<std::unique_ptr<SemanticPrior>> make_semantic_prior(const MaskingConfig& config) {
  if (!config.enabled) return std::unique_ptr<SemanticPrior>();
  switch (config.semantic_source()) {
    case SemanticSource::kHog:
      return std::unique_ptr<SemanticPrior>(std::make_unique<HogPrior>());
    case SemanticSource::kOnnx: {
      try {
        cv::dnn::Net net = cv::dnn::readNetFromONNX(config.onnx_model());
        if (net.empty()) throw cv::Exception(0, "empty network", "", "", 0);
        return std::unique_ptr<SemanticPrior>(
            std::make_unique<OnnxPrior>(std::move(net), config.onnx_threshold));
      } catch (const cv::Exception& e) {
        return Error{ErrorCode::kUnreadable, "masking.semantic: cannot load ONNX model '" +
                                                 config.onnx_model() + "': " + e.what()};
      }
    }
    case SemanticSource::kBus:
      return Error{ErrorCode::kInvalidArgument,
                   "masking.semantic: bus takes an external segmenter's masks from the bus, which "
                   "only splatmapd reads; here use none, recording, hog or onnx:PATH"};
    case SemanticSource::kNone:
    case SemanticSource::kRecording:
      break;
  }
  return std::unique_ptr<SemanticPrior>();
}

}  // namespace splatmap
