#pragma once
// A KITTI odometry sequence folder as it is distributed (and as SemanticKITTI extends it):
//   velodyne/NNNNNN.bin   motion-compensated scans, float32 x y z reflectance
//   times.txt             one time in seconds per scan
//   poses.txt             optional: 12 numbers per scan, the left camera's pose (cam0 of
//                         calib.txt) in the first camera frame
//   calib.txt             optional: P0..P3 and Tr (velodyne -> cam0)
//   image_2/, image_3/    optional: images named by scan index
// The folder source, the trajectory file odometry and `semesh info` read it through here,
// so that such a folder runs with no settings beyond its path.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "semesh/export.hpp"
#include "semesh/time.hpp"

namespace semesh {

struct SEMESH_API KittiSequence {
  std::string root;
  std::string velodyne_dir;
  std::string times_file;  ///< empty when the folder has none
  std::string calib_file;  ///< empty when the folder has none
  std::string poses_file;  ///< empty when the folder has none
  std::vector<std::string> image_dirs;  ///< names of the image_0..image_3 folders present

  /// The layout of `folder` when it holds a velodyne/ folder, else nothing.
  static std::optional<KittiSequence> detect(const std::string& folder);
};

/// A KITTI 3x4 [R | t] as a rigid transform; R is made exactly orthonormal. Throws
/// DataError at `where` (file:line) when R is not a rotation to 1e-4.
SEMESH_API Eigen::Isometry3d kittiRigid(const Eigen::Matrix<double, 3, 4>& m, const std::string& where);

/// A file named `name` (times.txt, calib.txt) in the folder of `poses_path`, where a KITTI
/// sequence keeps it beside poses.txt; "" when there is none. The trajectory file odometry
/// and `semesh info` take their defaults from here, so both read the same files.
SEMESH_API std::string kittiFileBeside(const std::string& poses_path, const std::string& name);

/// KITTI's times.txt: one time in seconds a line. Throws DataError naming file and line.
SEMESH_API std::vector<Timestamp> readKittiTimes(const std::string& path);

/// T_cam0_velo from a KITTI calib.txt (`Tr:` of the odometry benchmark or `Tr_velo_to_cam:`
/// of the object one; 12 numbers, row-major 3x4); nothing when the file has neither key.
/// Throws DataError naming the file and line for a malformed entry.
SEMESH_API std::optional<Eigen::Isometry3d> readKittiVeloToCam(const std::string& calib_path);

}  // namespace semesh
