// Odometry `trajectory_file`: poses from a TUM or KITTI file instead of estimating them
// (ground truth, or a trajectory computed elsewhere such as FAST-LIO2's), with optional
// deskewing of every point from its own time.
#include <boost/filesystem.hpp>

#include "semesh/util/deskew.hpp"
#include "semesh/util/kitti_sequence.hpp"
#include "semesh/log.hpp"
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
    const std::string path = p.getPath("path");
    if (!boost::filesystem::is_regular_file(path)) throw p.error("path", "no such file '" + path + "'");
    std::vector<StampedPose> poses = readPoses(p, path);
    std::string frame = p.getString("frame");
    if (frame == "auto") frame = format_ == TrajectoryFormat::Tum ? "imu" : kittiCalib(p, path).empty() ? "lidar" : "kitti_camera";
    if (frame == "kitti_camera") {
      // KITTI's poses place the left camera (cam0) in the first camera frame; the LiDAR's
      // are T_L0_Li = Tr^-1 * P_i * Tr with Tr = T_cam0_velo, in the first LiDAR frame,
      // whose z is up (the camera frame's is not).
      const std::string calib = kittiCalib(p, path);
      if (calib.empty()) throw p.error("calib", "frame kitti_camera needs KITTI's calib.txt (none beside '" + path + "')");
      const auto Tr = readKittiVeloToCam(calib);
      if (!Tr) throw DataError(calib, "has no Tr (or Tr_velo_to_cam) line for frame kitti_camera");
      for (auto& s : poses) s.T_W_I = Tr->inverse() * s.T_W_I * *Tr;
      logInfo("trajectory_file: " + path + " holds the left camera's poses (KITTI); converted to the LiDAR's with the Tr of " + calib);
      frame = "lidar";
    } else if (format_ == TrajectoryFormat::Kitti && !p.isGiven("frame")) {
      logInfo("trajectory_file: " + path + " taken as the LiDAR's poses (KITTI numbers, no calib.txt beside it; set frame: to change)");
    }
    if (frame == "lidar") {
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
  /// TUM or KITTI, as given or detected; KITTI's stamps from `times`, else from the
  /// times.txt beside the poses (a KITTI sequence folder holds both).
  std::vector<StampedPose> readPoses(const ParamSet& p, const std::string& path) {
    const std::string format = p.getString("format");
    format_ = format == "tum" ? TrajectoryFormat::Tum : format == "kitti" ? TrajectoryFormat::Kitti : detectTrajectoryFormat(path);
    if (format_ == TrajectoryFormat::Tum) return readTumTrajectory(path);
    std::string times = p.getPath("times");
    if (times.empty()) {
      times = kittiFileBeside(path, "times.txt");
      if (times.empty())
        throw p.error("times", "'" + path + "' holds KITTI poses, which carry no time stamps, and there is no times.txt beside it: "
                               "give times: (a file of one time in seconds per pose)");
    }
    return readKittiTrajectory(path, times);
  }

  /// The KITTI calib.txt that goes with the poses: `calib`, else one beside them.
  static std::string kittiCalib(const ParamSet& p, const std::string& path) {
    if (!p.getPath("calib").empty()) return p.getPath("calib");
    return kittiFileBeside(path, "calib.txt");
  }

  TrajectoryFormat format_ = TrajectoryFormat::Tum;
  bool deskew_;
  Eigen::Isometry3d T_I_L_;
  Timestamp offset_;
  PoseTrack track_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::path("path", "", "trajectory file").mandatory(),
          ParamSpec::text("format", "auto", "tum (t tx ty tz qx qy qz qw), kitti (3x4 per line), or auto: from the first pose line")
              .oneOf({"auto", "tum", "kitti"}),
          ParamSpec::path("times", "", "for kitti: a file with one time in seconds per pose (default: times.txt beside the poses)"),
          ParamSpec::text("frame", "auto",
                          "the frame the poses place in the world: imu, lidar, kitti_camera (KITTI's left camera, converted with "
                          "calib.txt's Tr), or auto: imu for TUM; for KITTI kitti_camera when a calib.txt is beside, else lidar")
              .oneOf({"auto", "imu", "lidar", "kitti_camera"}),
          ParamSpec::path("calib", "", "for kitti_camera: KITTI's calib.txt (default: the one beside the poses)"),
          ParamSpec::boolean("deskew", true, "move every point to the scan-end time using the poses at its own time"),
          ParamSpec::real("time_offset", 0.0, "added to the file's stamps [s]").range(-1e6, 1e6)};
}

}  // namespace

SEMESH_PLUGIN(TrajectoryFileOdometry, "trajectory_file", semesh::StageKind::Odometry,
              "poses from a TUM or KITTI trajectory file (SE(3)-interpolated), optional deskew", schema)
