#pragma once
// What a ROS1 bag holds, for `semesh info`: per topic its type, message count, time span
// and rate, and for the types semesh reads what a pipeline needs to know (a cloud's point
// fields and which of them give per-point time and ring; an image's size and encoding).
#include <cstdint>
#include <string>
#include <vector>

#include "semesh/messages.hpp"

namespace semesh::rosio {

struct TopicSummary {
  std::string name, type;
  std::size_t messages = 0;
  Timestamp first = 0, last = 0;  ///< bag receive times
  /// Messages per second over the span (0 for fewer than two).
  double rate() const;
  // sensor_msgs/PointCloud2: from the first message.
  std::vector<std::string> fields;  ///< "x:float32", ...
  std::uint32_t width = 0, height = 0;
  std::string time_convention;      ///< what the decoder reads per-point time from ("" none)
  std::string ring_field;           ///< "" none
  // sensor_msgs/Image and CompressedImage: from the first message.
  std::uint32_t image_width = 0, image_height = 0;
  std::string encoding;             ///< rgb8, mono8, ... or the compressed format
};

struct BagSummary {
  std::string path;
  std::uintmax_t bytes = 0;
  Timestamp begin = 0, end = 0;
  std::vector<TopicSummary> topics;  ///< by name
};

/// Throws DataError naming the file when it is no bag or cannot be read.
BagSummary summarizeBag(const std::string& path);

/// A topic's message times, in order: a cloud's header stamp, else the receive time (for
/// what a trajectory file covers).
std::vector<Timestamp> messageTimes(const std::string& path, const std::string& topic);

}  // namespace semesh::rosio
