// PCL's generalized ICP as lidar_odometry's second registration, kept so that a user
// can compare it with the point-to-plane default on their own data (docs/benchmarks.md
// has both on the simulated walks). PCL's registration templates trip GCC 12's
// -Warray-bounds on Eigen's SSE loads (a false positive inside PCL's code, as in
// libs/eval's ICP refinement); the warning is silenced for this file only.
#pragma GCC diagnostic ignored "-Warray-bounds"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>

#include "registration.hpp"

namespace semesh::lidar_odometry {
namespace {

class Gicp : public ScanRegistration {
 public:
  Gicp(const RegistrationSettings& s, double target_radius) : s_(s), radius_(target_radius) {}

  RegistrationResult align(const std::vector<Eigen::Vector3d>& pts, const LocalMap& map, const Eigen::Isometry3d& guess,
                           double threshold, bool /*again*/) override {
    auto source = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    source->reserve(pts.size());
    for (const auto& p : pts) source->emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    auto target = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    const Eigen::Vector3f centre = guess.translation().cast<float>();
    const float r2 = static_cast<float>(radius_ * radius_);
    map.forEachPoint([&](const Eigen::Vector3f& p) {
      if ((p - centre).squaredNorm() <= r2) target->emplace_back(p.x(), p.y(), p.z());
    });
    RegistrationResult r;
    r.T_W_L = guess;
    if (source->size() < 20 || target->size() < 20) return r;
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    gicp.setInputSource(source);
    gicp.setInputTarget(target);
    gicp.setMaxCorrespondenceDistance(threshold);
    gicp.setMaximumIterations(s_.max_iterations);
    gicp.setTransformationEpsilon(s_.convergence * s_.convergence);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    gicp.align(aligned, guess.matrix().cast<float>());
    if (!gicp.hasConverged()) return r;
    Eigen::Matrix4d M = gicp.getFinalTransformation().cast<double>();
    Eigen::Quaterniond q(Eigen::Matrix3d(M.topLeftCorner<3, 3>()));
    q.normalize();
    r.T_W_L.linear() = q.toRotationMatrix();
    r.T_W_L.translation() = M.topRightCorner<3, 1>();
    // PCL does not expose its final correspondence count: a converged alignment counts
    // every source point, and the plugin's minimum then tests the scan's size.
    r.correspondences = static_cast<int>(source->size());
    r.iterations = 0;  // PCL keeps its iteration count protected
    return r;
  }

 private:
  RegistrationSettings s_;
  double radius_;
};

}  // namespace

std::unique_ptr<ScanRegistration> makeGicp(const RegistrationSettings& settings, double target_radius) {
  return std::make_unique<Gicp>(settings, target_radius);
}

}  // namespace semesh::lidar_odometry
