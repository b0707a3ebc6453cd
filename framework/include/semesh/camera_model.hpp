#pragma once
// Projection of camera-frame points into pixels: pinhole + radtan (OpenCV's k1 k2 p1 p2
// [k3]) and equidistant (OpenCV fisheye k1..k4), written out for speed and tested against
// cv::projectPoints and cv::fisheye::projectPoints.
#include <Eigen/Core>

#include "semesh/calibration.hpp"
#include "semesh/export.hpp"

namespace semesh {

class SEMESH_API CameraModel {
 public:
  explicit CameraModel(const CameraIntrinsics& intrinsics);
  /// Pixel of p_C (x right, y down, z forward) without any check (OpenCV's result).
  Eigen::Vector2d distort(const Eigen::Vector3d& p_C) const;
  /// Pixel of p_C when it lies in front (z > min_depth), inside the field of view the
  /// distortion model is valid in, and inside the image; false otherwise.
  bool project(const Eigen::Vector3d& p_C, Eigen::Vector2d& uv, double min_depth = 0.05) const;
  int width() const { return in_.width; }
  int height() const { return in_.height; }

 private:
  CameraIntrinsics in_;
  double k_[5] = {0, 0, 0, 0, 0};
  /// Squared normalised radius beyond which radtan folds back (from the image corners):
  /// points there would land in the image by accident.
  double max_r2_ = 1e12;
  double max_theta_ = M_PI;  ///< equidistant: the largest ray angle that reaches the image
};

}  // namespace semesh
