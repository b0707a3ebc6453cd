#include "semesh/io/rosbag/bag_messages.hpp"

#include <map>

#include <rosbag/view.h>

namespace semesh::rosio {

PointCloud2View viewOf(const sensor_msgs::PointCloud2& msg, const std::string& topic) {
  PointCloud2View v;
  v.topic = topic;
  v.stamp = toStamp(msg.header.stamp);
  v.height = msg.height;
  v.width = msg.width;
  v.point_step = msg.point_step;
  v.row_step = msg.row_step;
  v.is_bigendian = msg.is_bigendian != 0;
  for (const auto& f : msg.fields) v.fields.push_back(FieldDesc{f.name, f.offset, f.datatype, f.count});
  v.data = msg.data.data();
  v.size = msg.data.size();
  return v;
}

ImuSample toImu(const sensor_msgs::Imu& msg) {
  ImuSample s;
  s.stamp = toStamp(msg.header.stamp);
  s.gyro = Eigen::Vector3d(msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z);
  s.accel = Eigen::Vector3d(msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z);
  return s;
}

sensor_msgs::Imu fromImu(const ImuSample& imu, const std::string& frame_id) {
  sensor_msgs::Imu m;
  m.header.stamp = toRosTime(imu.stamp);
  m.header.frame_id = frame_id;
  m.orientation_covariance[0] = -1;  // no orientation estimate
  m.angular_velocity.x = imu.gyro.x();
  m.angular_velocity.y = imu.gyro.y();
  m.angular_velocity.z = imu.gyro.z();
  m.linear_acceleration.x = imu.accel.x();
  m.linear_acceleration.y = imu.accel.y();
  m.linear_acceleration.z = imu.accel.z();
  return m;
}

std::vector<std::pair<std::string, std::string>> bagTopics(const rosbag::Bag& bag) {
  rosbag::View view(bag);
  std::map<std::string, std::string> topics;
  for (const rosbag::ConnectionInfo* c : view.getConnections()) topics[c->topic] = c->datatype;
  return {topics.begin(), topics.end()};
}

}  // namespace semesh::rosio
