// Test odometry: the platform moves along +x at `speed` m/s; records what it was given.
#include <fstream>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class ConstantVelocityOdometry : public Odometry {
 public:
  explicit ConstantVelocityOdometry(const StageInit& init)
      : speed_(init.params.getDouble("speed")), log_(init.params.getPath("log")),
        nan_pose_at_(static_cast<int>(init.params.getInt("nan_pose_at_scan"))), needs_imu_(init.params.getBool("needs_imu")) {}
  bool needsImu() const override { return needs_imu_; }
  void addImu(const ImuSample& imu) override {
    if (imu.stamp < last_imu_) ++imu_out_of_order_;
    if (!imu.gyro.allFinite() || !imu.accel.allFinite()) ++imu_nonfinite_;
    last_imu_ = imu.stamp;
    ++imu_count_;
  }
  bool processScan(const LidarScan& scan, OdometryOutput& out) override {
    std::int32_t last = 0;
    for (const auto& p : scan.cloud->points) last = std::max(last, p.t_ns);
    out.stamp = scan.stamp + last;
    out.T_W_I = *poseAt(out.stamp);
    if (++scans_ == nan_pose_at_) out.T_W_I.translation().x() = NAN;
    out.deskewed = scan.cloud;
    if (!log_.empty()) {
      std::ofstream f(log_, std::ios::app);
      f << "scan " << scan.stamp << " points " << scan.cloud->size() << " imu " << imu_count_ << " imu_ooo "
        << imu_out_of_order_ << " imu_nonfinite " << imu_nonfinite_ << "\n";
    }
    return true;
  }
  std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const override {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = speed_ * toSeconds(t);
    return T;
  }

 private:
  double speed_;
  std::string log_;
  Timestamp last_imu_ = 0;
  int imu_count_ = 0, imu_out_of_order_ = 0, imu_nonfinite_ = 0;
  int nan_pose_at_, scans_ = 0;
  bool needs_imu_ = false;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("speed", 1.0, "platform speed along x, m/s").range(-100, 100),
          ParamSpec::path("log", "", "append one line per scan to this file (empty: no log)"),
          ParamSpec::integer("nan_pose_at_scan", 0, "give this scan (1-based) a NaN pose (0: none)").range(0, 1000000),
          ParamSpec::boolean("needs_imu", false, "needsImu(): an inertial odometry")};
}

}  // namespace

SEMESH_PLUGIN(ConstantVelocityOdometry, "test_odometry", semesh::StageKind::Odometry, "constant-velocity poses for framework tests", schema)
