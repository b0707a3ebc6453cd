#pragma once
// Turning a segmentation network's outputs into a panoptic mask. Pure functions of
// matrices, so they are tested without a network.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "semesh/class_table.hpp"
#include "semesh/messages.hpp"

namespace semesh::onnx_seg {

/// What the class output holds.
enum class ScoreKind {
  Logits,         ///< 1xKxhxw raw scores; confidence = softmax maximum
  Probabilities,  ///< 1xKxhxw scores that already sum to one; confidence = maximum
  ClassMap        ///< 1x1xhxw or 1xhxw channel index per pixel (argmax done in the model)
};
ScoreKind scoreKindFromName(const std::string& name);  ///< "logits", "probabilities", "class_map"

/// Per-pixel result at the network's output resolution.
struct ClassPrediction {
  cv::Mat channel;     ///< CV_32S output channel index per pixel
  cv::Mat confidence;  ///< CV_32F in [0, 1]
};

/// Checks the class output's shape against the declared decoding and the expected number
/// of classes; returns "" when it fits, else what is wrong (for a start-up error).
std::string checkClassOutput(const cv::Mat& blob, ScoreKind kind, int expected_classes);
/// Same for an instance output, which must match the class output's height and width.
std::string checkInstanceOutput(const cv::Mat& blob, const cv::Size& class_output_size);
/// Height x width of a class or instance output.
cv::Size spatialSize(const cv::Mat& blob);

/// Argmax and confidence of a class output (shape already checked).
ClassPrediction decodeClasses(const cv::Mat& blob, ScoreKind kind, int classes);

struct PanopticOptions {
  /// Output channel -> semantic class id.
  std::vector<std::uint16_t> channel_class;
  /// Pixels less confident than this are left void.
  float min_confidence = 0.0f;
  /// Segments smaller than this many pixels (at the image's resolution) are left void.
  int min_segment_pixels = 0;
};

/// Segments of one frame: stuff classes one segment each; thing classes one segment per
/// instance id when `instances` (CV_32S at the prediction's size, 0 = none) is given, else
/// per 8-connected component. Score = mean confidence. The result has the image's size
/// (labels nearest-neighbour, confidence bilinear).
PanopticMask assemblePanoptic(const ClassPrediction& prediction, const cv::Mat& instances, const ClassTable& classes,
                              const PanopticOptions& options, const cv::Size& image_size);

/// An instance output (float or integer valued) as CV_32S ids, rounded.
cv::Mat instanceIds(const cv::Mat& blob);

}  // namespace semesh::onnx_seg
