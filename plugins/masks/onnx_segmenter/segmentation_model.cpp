#include "segmentation_model.hpp"

#include <filesystem>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include "semesh/errors.hpp"

namespace semesh::onnx_seg {

ModelError::~ModelError() = default;

namespace {

// ONNX files are protobuf messages whose first field is ir_version (field 1, varint):
// the byte 0x08. Checking it turns "random file" into a clear message before protobuf
// parsing produces a less readable one.
bool looksLikeOnnx(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  char first = 0;
  return static_cast<bool>(in.get(first)) && first == 0x08;
}

}  // namespace

std::string shapeText(const cv::Mat& blob) {
  std::string s;
  for (int d = 0; d < blob.dims; ++d) s += (d ? "x" : "") + std::to_string(blob.size[d]);
  return s.empty() ? "(empty)" : s;
}

SegmentationModel::SegmentationModel(const std::string& file, const InputSpec& input) : file_(file), input_(input) {
  auto fail = [&](const std::string& why) { return ModelError(file + ": " + why); };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw fail("the model file does not exist");
  if (!looksLikeOnnx(file)) throw fail("not an ONNX model (an ONNX file is a protobuf ModelProto)");
  try {
    net_ = cv::dnn::readNetFromONNX(file);
  } catch (const cv::Exception& e) {
    throw fail(std::string("OpenCV cannot read this ONNX model: ") + e.err);
  }
  if (net_.empty()) throw fail("OpenCV read the ONNX model but it has no layers");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  output_names_ = net_.getUnconnectedOutLayersNames();
  selected_ = output_names_;
}

void SegmentationModel::selectOutputs(const std::vector<std::string>& names) {
  for (const auto& n : names) {
    bool known = false;
    for (const auto& o : output_names_) known = known || o == n;
    if (!known) {
      std::string list;
      for (const auto& o : output_names_) list += (list.empty() ? "" : ", ") + o;
      throw ModelError(file_ + ": the model has no output '" + n + "' (its outputs: " + list + ")");
    }
  }
  selected_ = names;
}

cv::Mat SegmentationModel::blobFor(const cv::Mat& image) const {
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 3)
    bgr = image;
  else
    throw Error("onnx_segmenter: camera images must have 1 or 3 channels, got " + std::to_string(image.channels()));
  cv::Mat resized;
  const bool shrinking = bgr.cols > input_.size.width || bgr.rows > input_.size.height;
  cv::resize(bgr, resized, input_.size, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (input_.rgb) cv::cvtColor(resized, resized, cv::COLOR_BGR2RGB);
  cv::Mat normalised;
  resized.convertTo(normalised, CV_32F, input_.scale);
  normalised -= input_.mean;
  cv::divide(normalised, input_.std, normalised);
  return cv::dnn::blobFromImage(normalised);  // HWC -> 1x3xHxW, no further scaling
}

std::vector<cv::Mat> SegmentationModel::forward(const cv::Mat& blob) {
  net_.setInput(blob);
  std::vector<cv::Mat> outs;
  try {
    net_.forward(outs, selected_);
  } catch (const cv::Exception& e) {
    throw DataError(file_, std::string("the model failed to run: ") + e.err);
  }
  return outs;
}

std::vector<cv::Mat> SegmentationModel::run(const cv::Mat& image) { return forward(blobFor(image)); }

std::vector<cv::Mat> SegmentationModel::runOnBlank() {
  const int shape[] = {1, 3, input_.size.height, input_.size.width};
  return forward(cv::Mat(4, shape, CV_32F, cv::Scalar(0)));
}

}  // namespace semesh::onnx_seg
