#pragma once
// Stamped pose sequences: reading TUM / KITTI files, SE(3) interpolation.
#include <optional>
#include <string>
#include <vector>

#include "semesh/export.hpp"
#include "semesh/messages.hpp"

namespace semesh {

/// Reads "t tx ty tz qx qy qz qw" lines ('#' comments allowed). Throws DataError naming
/// the file and line for malformed lines, non-increasing stamps or non-unit quaternions.
SEMESH_API std::vector<StampedPose> readTumTrajectory(const std::string& path);
/// Reads KITTI poses (12 numbers a line, 3x4 row-major) with stamps from `times_path`
/// (one time in seconds a line, as KITTI's times.txt).
SEMESH_API std::vector<StampedPose> readKittiTrajectory(const std::string& path, const std::string& times_path);

enum class TrajectoryFormat { Auto, Tum, Kitti };
/// The format of a trajectory file from its first pose line: 8 numbers are TUM, 12 KITTI.
/// Throws DataError naming the file and line when it is neither.
SEMESH_API TrajectoryFormat detectTrajectoryFormat(const std::string& path);
/// TUM or KITTI (`Auto`: detected). KITTI poses carry no stamps: `times_path` (KITTI's
/// times.txt) is required for them, and its absence is an error naming the option
/// `times_option` a user would set.
SEMESH_API std::vector<StampedPose> readTrajectory(const std::string& path, TrajectoryFormat format, const std::string& times_path,
                                                   const std::string& times_option);
SEMESH_API void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

/// Interpolation in SE(3): slerp of the rotation, linear translation.
SEMESH_API Eigen::Isometry3d interpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s);

/// A time-sorted pose sequence answering pose(t) inside its span.
class SEMESH_API PoseTrack {
 public:
  PoseTrack() = default;
  explicit PoseTrack(std::vector<StampedPose> poses);
  std::optional<Eigen::Isometry3d> at(Timestamp t) const;
  bool empty() const { return poses_.empty(); }
  Timestamp begin() const { return poses_.front().stamp; }
  Timestamp end() const { return poses_.back().stamp; }
  const std::vector<StampedPose>& poses() const { return poses_; }

 private:
  std::vector<StampedPose> poses_;
};

}  // namespace semesh
