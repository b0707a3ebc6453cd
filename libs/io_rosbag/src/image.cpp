#include "semesh/io/rosbag/image.hpp"

#include <opencv2/imgproc.hpp>

#include "semesh/errors.hpp"
#include "semesh/util/image_codec.hpp"

namespace semesh::rosio {

cv::Mat decodeRawImage(const std::string& topic, const std::string& encoding, std::uint32_t width, std::uint32_t height,
                       std::uint32_t step, const std::uint8_t* data, std::size_t size) {
  int type = -1, conversion = -1;
  if (encoding == "rgb8") { type = CV_8UC3; conversion = cv::COLOR_RGB2BGR; }
  else if (encoding == "bgr8" || encoding == "8UC3") { type = CV_8UC3; }
  else if (encoding == "rgba8") { type = CV_8UC4; conversion = cv::COLOR_RGBA2BGR; }
  else if (encoding == "bgra8") { type = CV_8UC4; conversion = cv::COLOR_BGRA2BGR; }
  else if (encoding == "mono8" || encoding == "8UC1") { type = CV_8UC1; }
  else if (encoding == "mono16" || encoding == "16UC1") { type = CV_16UC1; }
  else if (encoding == "bayer_rggb8") { type = CV_8UC1; conversion = cv::COLOR_BayerBG2BGR; }
  else if (encoding == "bayer_bggr8") { type = CV_8UC1; conversion = cv::COLOR_BayerRG2BGR; }
  else if (encoding == "bayer_gbrg8") { type = CV_8UC1; conversion = cv::COLOR_BayerGR2BGR; }
  else if (encoding == "bayer_grbg8") { type = CV_8UC1; conversion = cv::COLOR_BayerGB2BGR; }
  else
    throw DataError(topic, "unsupported image encoding '" + encoding +
                               "' (supported: rgb8, bgr8, rgba8, bgra8, mono8, mono16, bayer_rggb8, bayer_bggr8, bayer_gbrg8, bayer_grbg8)");
  const std::size_t row_bytes = static_cast<std::size_t>(width) * CV_ELEM_SIZE(type);
  if (width == 0 || height == 0) throw DataError(topic, "image has size " + std::to_string(width) + "x" + std::to_string(height));
  if (step < row_bytes) throw DataError(topic, "image step " + std::to_string(step) + " is shorter than a row (" + std::to_string(row_bytes) + " bytes)");
  if (static_cast<std::size_t>(step) * height > size)
    throw DataError(topic, "image data holds " + std::to_string(size) + " bytes, " + std::to_string(height) + " rows of " + std::to_string(step) + " need more");
  const cv::Mat view(static_cast<int>(height), static_cast<int>(width), type, const_cast<std::uint8_t*>(data), step);
  cv::Mat out;
  if (conversion >= 0) cv::cvtColor(view, out, conversion);
  else if (type == CV_16UC1) view.convertTo(out, CV_8UC1, 1.0 / 256.0);
  else out = view.clone();
  return out;
}

cv::Mat decodeCompressedImage(const std::string& topic, const std::uint8_t* data, std::size_t size) {
  if (size == 0) throw DataError(topic, "compressed image is empty");
  cv::Mat img = decodeImage(data, size, ImageChannels::AsStored, topic);
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 256.0);
  return img;
}

}  // namespace semesh::rosio
