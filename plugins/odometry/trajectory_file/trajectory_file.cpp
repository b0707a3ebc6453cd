// Odometry `trajectory_file`: poses from a TUM or KITTI file instead of estimating them
// (ground truth, or a trajectory computed elsewhere such as FAST-LIO2's), with optional
// deskewing of every point from its own time.
#include <boost/filesystem.hpp>

#include "semesh/util/deskew.hpp"
#include "semesh/plugin.hpp"
#include "semesh/util/trajectory.hpp"

namespace {

using namespace semesh;

class TrajectoryFileOdometry : public Odometry {
 public:
  explicit TrajectoryFileOdometry(const StageInit& init)
      : deskew_(init.params.getBool("deskew")), T_I_L_(init.calibration.T_I_L),
        offset_(fromSeconds(init.params.getDouble("time_offset"))) {
    const ParamSet& p = init.params;
    if (!boost::filesystem::is_regular_file(p.getPath("path"))) throw p.error("path", "no such file '" + p.getPath("path") + "'");
    std::vector<StampedPose> poses = p.getString("format") == "kitti"
                                         ? readKittiTrajectory(p.getPath("path"), p.getPath("times"))
                                         : readTumTrajectory(p.getPath("path"));
    if (p.getString("frame") == "lidar") {
      // The file holds T_W_L; the pipeline works with T_W_I = T_W_L * T_L_I.
      const Eigen::Isometry3d T_L_I = T_I_L_.inverse();
      for (auto& s : poses) s.T_W_I = s.T_W_I * T_L_I;
    }
    for (auto& s : poses) s.stamp += offset_;
    track_ = PoseTrack(std::move(poses));
  }

  void addImu(const ImuSample&) override {}

  bool processScan(const LidarScan& scan, OdometryOutput& out) override {
    std::int32_t last = 0;
    for (const auto& p : scan.cloud->points) last = std::max(last, p.t_ns);
    out.stamp = scan.stamp + last;
    const auto end_pose = track_.at(out.stamp);
    if (!end_pose) {
      if (report_) {
        report_->count("odometry.scans_outside_trajectory");
        report_->warnOnce("trajectory_file.outside", "trajectory_file: the scan ending " + std::to_string(toSeconds(out.stamp)) +
                                                         " s lies outside the trajectory file's time span; such scans are skipped (see counters)");
      }
      return false;
    }
    out.T_W_I = *end_pose;
    if (!deskew_) {
      out.deskewed = scan.cloud;
      return true;
    }
    auto cloud = std::make_shared<LidarCloud>(*scan.cloud);
    deskewInPlace(*cloud, scan.stamp, out.T_W_I * T_I_L_, [&](Timestamp t) -> Eigen::Isometry3d {
      const auto pose = track_.at(t);
      return (pose ? *pose : out.T_W_I) * T_I_L_;
    });
    out.deskewed = cloud;
    return true;
  }

  std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const override { return track_.at(t); }

 private:
  bool deskew_;
  Eigen::Isometry3d T_I_L_;
  Timestamp offset_;
  PoseTrack track_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::path("path", "", "trajectory file").mandatory(),
          ParamSpec::text("format", "tum", "tum (t tx ty tz qx qy qz qw) or kitti (3x4 per line)").oneOf({"tum", "kitti"}),
          ParamSpec::path("times", "", "for kitti: a file with one time in seconds per pose"),
          ParamSpec::text("frame", "imu", "which frame the poses describe in the world").oneOf({"imu", "lidar"}),
          ParamSpec::boolean("deskew", true, "move every point to the scan-end time using the poses at its own time"),
          ParamSpec::real("time_offset", 0.0, "added to the file's stamps [s]").range(-1e6, 1e6)};
}

}  // namespace

SEMESH_PLUGIN(TrajectoryFileOdometry, "trajectory_file", semesh::StageKind::Odometry,
              "poses from a TUM or KITTI trajectory file (SE(3)-interpolated), optional deskew", schema)
