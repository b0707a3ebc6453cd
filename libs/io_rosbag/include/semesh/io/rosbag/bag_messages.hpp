#pragma once
// Adapters between Debian's ROS1 message types and semesh's messages.
#include <rosbag/bag.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include "semesh/io/rosbag/image.hpp"
#include "semesh/util/point_fields.hpp"
#include "semesh/messages.hpp"

namespace semesh::rosio {

inline Timestamp toStamp(const ros::Time& t) { return static_cast<Timestamp>(t.sec) * kNsPerSecond + t.nsec; }
inline ros::Time toRosTime(Timestamp t) {
  ros::Time r;
  r.sec = static_cast<std::uint32_t>(t / kNsPerSecond);
  r.nsec = static_cast<std::uint32_t>(t % kNsPerSecond);
  return r;
}

PointCloud2View viewOf(const sensor_msgs::PointCloud2& msg, const std::string& topic);
ImuSample toImu(const sensor_msgs::Imu& msg);
sensor_msgs::Imu fromImu(const ImuSample& imu, const std::string& frame_id);

/// Names and types of the topics in an open bag.
std::vector<std::pair<std::string, std::string>> bagTopics(const rosbag::Bag& bag);

}  // namespace semesh::rosio
