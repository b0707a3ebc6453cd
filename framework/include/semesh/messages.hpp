#pragma once
// Messages that flow between stages. Transforms follow T_A_B: p_A = T_A_B * p_B.
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "semesh/point_types.hpp"
#include "semesh/time.hpp"

namespace semesh {

struct ImuSample {
  Timestamp stamp = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< rad/s in frame I
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< m/s^2 (specific force) in frame I
};

struct LidarScan {
  Timestamp stamp = 0;   ///< reference time; each point's own time is stamp + t_ns
  int lidar_index = 0;   ///< which LiDAR (several may be configured)
  LidarCloud::Ptr cloud = std::make_shared<LidarCloud>();
};

struct CameraFrame {
  Timestamp stamp = 0;  ///< already corrected by the camera's time offset
  int camera_index = 0;
  cv::Mat image;        ///< BGR8 or MONO8
};

struct PanopticSegment {
  std::uint32_t id = 0;           ///< value in PanopticMask::segment_ids
  std::uint32_t category_id = 0;  ///< semantic class id
  bool is_thing = false;
  float score = 1.0f;
};

/// A panoptic segmentation of one camera frame.
struct PanopticMask {
  Timestamp stamp = 0;
  int camera_index = 0;
  cv::Mat segment_ids;  ///< CV_32SC1, 0 = void
  std::vector<PanopticSegment> segments;
  cv::Mat confidence;   ///< optional CV_32FC1 per-pixel score; empty when absent

  const PanopticSegment* find(std::uint32_t id) const {
    for (const auto& s : segments)
      if (s.id == id) return &s;
    return nullptr;
  }
};

struct StampedPose {
  Timestamp stamp = 0;
  Eigen::Isometry3d T_W_I = Eigen::Isometry3d::Identity();
};

/// A camera frame with the mask that belongs to it (mask may be absent).
struct LabelledFrame {
  CameraFrame frame;
  std::shared_ptr<const PanopticMask> mask;
};

/// What a DataSource yields: one sensor message.
using SensorEvent = std::variant<ImuSample, LidarScan, CameraFrame>;

inline Timestamp stampOf(const SensorEvent& e) {
  return std::visit([](const auto& m) { return m.stamp; }, e);
}

}  // namespace semesh
