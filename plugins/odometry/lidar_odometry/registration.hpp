#pragma once
// Scan-to-map registration for lidar_odometry, two ways behind one interface so that
// they can be compared on the same runs: our point-to-plane Gauss-Newton against the
// local map's planes, and PCL's generalized ICP against the local map's points.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "semesh/util/local_map.hpp"

namespace semesh::lidar_odometry {

struct RegistrationResult {
  Eigen::Isometry3d T_W_L = Eigen::Isometry3d::Identity();
  int correspondences = 0;  ///< in the last iteration
  int iterations = 0;
  /// Smallest / largest eigenvalue of the translation block of the normal equations:
  /// near zero, the geometry leaves a direction unconstrained (one wall, a long corridor).
  double translation_conditioning = 1;
};

struct RegistrationSettings {
  int max_iterations = 20;
  double convergence = 1e-4;  ///< stop when a step moves less than this [m, rad]
  double flatness = 0.1;      ///< a plane's 5 map points lie this close to it [m]
  double neighbourhood = 1.0; ///< ... and this close to the point matched to it [m]
};

class ScanRegistration {
 public:
  virtual ~ScanRegistration() = default;
  /// Aligns `points_L` (sensor frame) to `map`, starting from `guess`; correspondences
  /// farther than `threshold` are ignored and the rest weighted by a robust kernel whose
  /// scale is a third of it. `again`: the same points as the last call, nearly where that
  /// call left them (a later deskew round), so its correspondences are a good start.
  virtual RegistrationResult align(const std::vector<Eigen::Vector3d>& points_L, const LocalMap& map, const Eigen::Isometry3d& guess,
                                   double threshold, bool again = false) = 0;
};

/// Point-to-plane Gauss-Newton with a Geman-McClure kernel. Each point's plane comes from
/// its 5 nearest map points; planes are searched again while the steps are large and
/// kept once the pose has settled (the nearest points no longer change).
std::unique_ptr<ScanRegistration> makePointToPlane(const RegistrationSettings& settings);
/// pcl::GeneralizedIterativeClosestPoint from the map points within `target_radius` of
/// the guess (the target and its covariances are rebuilt for every scan).
std::unique_ptr<ScanRegistration> makeGicp(const RegistrationSettings& settings, double target_radius);

}  // namespace semesh::lidar_odometry
