#pragma once
// sensor_msgs/Image and CompressedImage payloads to OpenCV images (BGR8 or MONO8).
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace semesh::rosio {

/// Raw image: rgb8, bgr8, rgba8, bgra8, mono8, mono16, bayer_{rggb,bggr,gbrg,grbg}8.
/// Throws DataError naming the topic and the encoding (and the supported ones).
cv::Mat decodeRawImage(const std::string& topic, const std::string& encoding, std::uint32_t width, std::uint32_t height,
                       std::uint32_t step, const std::uint8_t* data, std::size_t size);

/// Compressed image (JPEG / PNG, as image_transport writes them).
cv::Mat decodeCompressedImage(const std::string& topic, const std::uint8_t* data, std::size_t size);

}  // namespace semesh::rosio
