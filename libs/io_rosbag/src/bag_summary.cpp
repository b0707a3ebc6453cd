#include "semesh/io/rosbag/bag_summary.hpp"

#include <algorithm>
#include <map>

#include <boost/filesystem.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "semesh/errors.hpp"
#include "semesh/io/rosbag/bag_messages.hpp"
#include "semesh/util/point_fields.hpp"

namespace semesh::rosio {

namespace {

const char* typeName(std::uint8_t datatype) {
  switch (datatype) {
    case INT8: return "int8";
    case UINT8: return "uint8";
    case INT16: return "int16";
    case UINT16: return "uint16";
    case INT32: return "int32";
    case UINT32: return "uint32";
    case FLOAT32: return "float32";
    case FLOAT64: return "float64";
    default: return "unknown";
  }
}

void openBag(rosbag::Bag& bag, const std::string& path) {
  if (!boost::filesystem::is_regular_file(path)) throw DataError(path, "no such file");
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw DataError(path, std::string("cannot open the bag: ") + e.what() +
                              " (a recording cut short has no index: `rosbag reindex` may recover it)");
  }
}

/// The first cloud decoded as a run would: which per-point time convention it carries.
void describeCloud(const sensor_msgs::PointCloud2& msg, TopicSummary& t) {
  const PointCloud2View view = viewOf(msg, t.name);
  t.width = view.width;
  t.height = view.height;
  for (const FieldDesc& f : view.fields) {
    t.fields.push_back(f.name + ":" + typeName(f.datatype) + (f.count > 1 ? "[" + std::to_string(f.count) + "]" : ""));
    if (t.ring_field.empty() && (f.name == "ring" || f.name == "laser_id" || f.name == "line")) t.ring_field = f.name;
  }
  DecodeOptions options;
  options.fallback = PointTime::None;
  DecodeStats stats;
  try {
    decodePointCloud2(view, options, stats);
    t.time_convention = stats.time_source;
  } catch (const Error& e) {
    t.time_convention = std::string("cannot be decoded: ") + e.what();
  }
}

/// What the first message of a topic of a type semesh reads tells about all of them.
void describeFirst(const rosbag::MessageInstance& m, TopicSummary& t) {
  if (t.type == "sensor_msgs/PointCloud2") {
    if (const auto cloud = m.instantiate<sensor_msgs::PointCloud2>()) describeCloud(*cloud, t);
  } else if (t.type == "sensor_msgs/Image") {
    if (const auto img = m.instantiate<sensor_msgs::Image>()) {
      t.image_width = img->width;
      t.image_height = img->height;
      t.encoding = img->encoding;
    }
  } else if (t.type == "sensor_msgs/CompressedImage") {
    if (const auto img = m.instantiate<sensor_msgs::CompressedImage>()) {
      t.encoding = img->format;
      const cv::Mat decoded = decodeCompressedImage(t.name, img->data.data(), img->data.size());
      t.image_width = static_cast<std::uint32_t>(decoded.cols);
      t.image_height = static_cast<std::uint32_t>(decoded.rows);
    }
  }
}

}  // namespace

double TopicSummary::rate() const {
  if (messages < 2 || last <= first) return 0;
  return static_cast<double>(messages - 1) / (static_cast<double>(last - first) / kNsPerSecond);
}

BagSummary summarizeBag(const std::string& path) {
  rosbag::Bag bag;
  openBag(bag, path);
  BagSummary s;
  s.path = path;
  s.bytes = boost::filesystem::file_size(path);
  std::map<std::string, TopicSummary> topics;
  try {
    rosbag::View all(bag);
    if (all.size() > 0) {
      s.begin = toStamp(all.getBeginTime());
      s.end = toStamp(all.getEndTime());
    }
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      TopicSummary& t = topics[c->topic];
      t.name = c->topic;
      t.type = c->datatype;
    }
    for (auto& [name, t] : topics) {
      rosbag::View view(bag, rosbag::TopicQuery(name));
      t.messages = view.size();
      if (t.messages == 0) continue;
      t.first = toStamp(view.getBeginTime());
      t.last = toStamp(view.getEndTime());
      for (const rosbag::MessageInstance& m : view) {  // the first message only
        describeFirst(m, t);
        break;
      }
    }
  } catch (const rosbag::BagException& e) {
    throw DataError(path, std::string("the bag could not be read: ") + e.what());
  }
  for (auto& [name, t] : topics) s.topics.push_back(std::move(t));
  return s;
}

std::vector<Timestamp> messageTimes(const std::string& path, const std::string& topic) {
  rosbag::Bag bag;
  openBag(bag, path);
  std::vector<Timestamp> out;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& m : view) {
      // A cloud's own stamp is what the odometry and a trajectory file are keyed by.
      const auto cloud = m.instantiate<sensor_msgs::PointCloud2>();
      out.push_back(cloud ? toStamp(cloud->header.stamp) : toStamp(m.getTime()));
    }
  } catch (const rosbag::BagException& e) {
    throw DataError(path, std::string("the bag could not be read: ") + e.what());
  }
  return out;
}

}  // namespace semesh::rosio
