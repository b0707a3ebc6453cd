#pragma once
// An ONNX network read by OpenCV's DNN module, with the input preprocessing a
// segmentation backbone expects (size, scale, per-channel mean and std, colour order).
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "semesh/errors.hpp"

namespace semesh::onnx_seg {

struct InputSpec {
  cv::Size size{320, 240};            ///< what the network takes (images are resized to it)
  bool rgb = true;                    ///< channel order the network was trained on
  double scale = 1.0 / 255.0;         ///< applied first: x = pixel * scale
  cv::Scalar mean{0, 0, 0};           ///< then (x - mean) / std, per channel in `rgb` order
  cv::Scalar std{1, 1, 1};
};

/// A model that cannot be used as declared; what() starts with the model file. The stage
/// turns it into a ConfigError at the parameter that named the file or the output.
class ModelError : public Error {
 public:
  using Error::Error;
  ~ModelError() override;
};

/// One network, run one frame at a time. Not thread-safe (one caller: the reader thread).
class SegmentationModel {
 public:
  /// Reads `file`; throws ModelError when it is missing, not ONNX or unreadable.
  SegmentationModel(const std::string& file, const InputSpec& input);

  /// Names of the graph's outputs, in the network's order.
  const std::vector<std::string>& outputNames() const { return output_names_; }
  /// Which outputs run() returns, by name; ModelError for a name the graph lacks.
  void selectOutputs(const std::vector<std::string>& names);

  /// The selected outputs for one BGR8 or MONO8 image of any size.
  std::vector<cv::Mat> run(const cv::Mat& image);
  /// The selected outputs for an all-zero input (start-up shape checks, warm-up).
  std::vector<cv::Mat> runOnBlank();

  const std::string& file() const { return file_; }
  const InputSpec& input() const { return input_; }

 private:
  cv::Mat blobFor(const cv::Mat& image) const;
  std::vector<cv::Mat> forward(const cv::Mat& blob);

  std::string file_;
  InputSpec input_;
  cv::dnn::Net net_;
  std::vector<std::string> output_names_, selected_;
};

/// "1x7x120x160" for error messages.
std::string shapeText(const cv::Mat& blob);

}  // namespace semesh::onnx_seg
