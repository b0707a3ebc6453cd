// Odometry `lio`: tightly coupled LiDAR-inertial odometry in the FAST-LIO2 mould. IMU
// propagation of an iterated error-state Kalman filter, deskew of every point to the scan
// end from the propagated poses, point-to-plane registration against an incremental,
// downsampled local map, and pose(t) from the IMU-propagated (and corrected) history.
#include <algorithm>
#include <deque>

#include "ieskf.hpp"
#include "semesh/util/local_map.hpp"
#include "semesh/util/deskew.hpp"
#include "semesh/plugin.hpp"
#include "semesh/spatial_key.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/util/so3.hpp"

namespace {

using namespace semesh;
using namespace semesh::lio;

struct TimedPose {
  Timestamp t;
  Eigen::Isometry3d T;
};

class LioOdometry : public Odometry {
 public:
  explicit LioOdometry(const StageInit& init) : T_I_L_(init.calibration.T_I_L), map_(init.params.getDouble("map_resolution")) {
    const ParamSet& p = init.params;
    init_time_ = fromSeconds(p.getDouble("init_time"));
    scan_voxel_ = p.getDouble("scan_voxel");
    max_iterations_ = static_cast<int>(p.getInt("max_iterations"));
    sigma_ = p.getDouble("point_noise");
    min_correspondences_ = static_cast<int>(p.getInt("min_correspondences"));
    plane_threshold_ = p.getDouble("plane_threshold");
    map_radius_ = p.getDouble("map_radius");
    noise_.gyro = p.getDouble("gyro_noise");
    noise_.accel = p.getDouble("accel_noise");
    noise_.gyro_bias = p.getDouble("gyro_bias_noise");
    noise_.accel_bias = p.getDouble("accel_bias_noise");
    gravity_ = p.getDouble("gravity");
    gyro_max_ = p.getDouble("gyro_saturation");
    accel_max_ = p.getDouble("accel_saturation");
    max_extrapolation_ = fromSeconds(p.getDouble("max_extrapolation"));
    if (!init.calibration.has_lidar_imu && report_) report_->warnOnce("lio.no_extrinsic", "lio: no calibration.lidar_imu given; using identity");
  }

  void addImu(const ImuSample& imu) override {
    if (imu.gyro.cwiseAbs().maxCoeff() > gyro_max_ || imu.accel.cwiseAbs().maxCoeff() > accel_max_) {
      if (report_) {
        report_->count("odometry.imu_saturated");
        report_->warnOnce("lio.saturated", "lio: IMU samples at or beyond the saturation limits (see counters)");
      }
    }
    if (!imu_.empty() && imu.stamp - imu_.back().stamp > 50000000 && report_) {
      report_->count("odometry.imu_gaps");
      report_->warnOnce("lio.gap", "lio: gaps of more than 50 ms between IMU samples (see counters)");
    }
    imu_.push_back(imu);
    if (!have_imu_) first_imu_ = imu.stamp;
    have_imu_ = true;
    last_imu_ = imu.stamp;
  }

  bool processScan(const LidarScan& scan, OdometryOutput& out) override {
    std::int32_t last = 0;
    for (const auto& q : scan.cloud->points) last = std::max(last, q.t_ns);
    const Timestamp t_end = scan.stamp + last;
    if (outsideImuSpan(scan.stamp, t_end)) return false;
    if (!initialized_) {
      // Gathering `init_time` of IMU data; the scan that completes it fixes the start state.
      if (report_) report_->count("odometry.scans_during_initialization");
      initialize(t_end);
      return false;
    }
    if (t_end <= t_state_) return false;  // an old scan: nothing to do

    // Propagate to the scan end, keeping the pose at every IMU sample for deskewing.
    std::vector<TimedPose> sweep{{t_state_, pose(filter_.x)}};
    propagateTo(t_end, &sweep);
    LidarCloud::Ptr deskewed = deskew(scan, sweep);
    const std::vector<Eigen::Vector3d> pts = downsample(*deskewed);

    const NavState prior = filter_.x;
    const Timestamp t_prev = t_state_;
    t_state_ = t_end;
    // The map takes every deskewed point (it keeps one per map cell), so its density does
    // not depend on how coarsely the scan is sampled for registration.
    if (map_.empty()) {
      insert(*deskewed);
    } else if (!update(pts, prior)) {
      if (report_) {
        report_->count("odometry.scans_imu_only");
        report_->warnOnce("lio.imu_only", "lio: scans with too few plane correspondences were not registered; the filter propagated on the IMU alone");
      }
    } else {
      insert(*deskewed);
    }
    recordHistory(t_prev, prior, sweep);
    if (++scans_ % 50 == 0) map_.prune(filter_.x.p, map_radius_);
    out.stamp = t_end;
    out.T_W_I = pose(filter_.x);
    out.deskewed = deskewed;
    return true;
  }

  bool needsImu() const override { return true; }  // it initialises and predicts from the IMU

  std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const override {
    if (history_.empty() || t < history_.front().t || t > history_.back().t) return std::nullopt;
    auto hi = std::lower_bound(history_.begin(), history_.end(), t, [](const TimedPose& p, Timestamp x) { return p.t < x; });
    if (hi->t == t || hi == history_.begin()) return hi->T;
    auto lo = std::prev(hi);
    return interpolatePose(lo->T, hi->T, static_cast<double>(t - lo->t) / static_cast<double>(hi->t - lo->t));
  }

  void finish() override {
    if (report_) report_->set("lio", {{"map_points", map_.size()}, {"gyro_bias", {filter_.x.bg.x(), filter_.x.bg.y(), filter_.x.bg.z()}},
                                      {"accel_bias", {filter_.x.ba.x(), filter_.x.ba.y(), filter_.x.ba.z()}}});
  }

 private:
  static Eigen::Isometry3d pose(const NavState& s) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = s.R;
    T.translation() = s.p;
    return T;
  }

  /// A scan far from every IMU sample would be placed by extrapolating the filter (a stamp
  /// 1000 s off put the geometry 93 km away): such scans are skipped and named.
  bool outsideImuSpan(Timestamp begin, Timestamp end) {
    if (!have_imu_) return false;  // initialisation decides (and names a missing IMU)
    const bool after = begin > last_imu_ + max_extrapolation_;
    const bool before = end < first_imu_ - max_extrapolation_;
    if (!after && !before) return false;
    if (report_) {
      report_->count("odometry.scans_outside_imu_span");
      report_->warnOnce("lio.outside_imu", "lio: the scan stamped " + std::to_string(toSeconds(begin)) + " s lies " +
                                               std::to_string(toSeconds(after ? begin - last_imu_ : first_imu_ - end)) +
                                               " s outside the IMU samples received so far (" + std::to_string(toSeconds(first_imu_)) +
                                               " .. " + std::to_string(toSeconds(last_imu_)) +
                                               " s); scans more than max_extrapolation away are skipped (see counters)");
    }
    return true;
  }

  /// Gravity and gyro bias from the first `init_time` of IMU data. A still platform gives
  /// the gyro bias as the mean rate; a moving one (rate or specific force varying) starts
  /// with zero bias and leaves it to the filter.
  bool initialize(Timestamp t_end) {
    if (imu_.empty()) {
      if (t_end - first_scan_ > 2 * init_time_ && first_scan_ != 0)
        throw DataError("lio", "no IMU samples arrived in the first " + std::to_string(toSeconds(t_end - first_scan_)) + " s: check the source's IMU topic");
      if (first_scan_ == 0) first_scan_ = t_end;
      return false;
    }
    if (imu_.back().stamp < t_end || t_end - imu_.front().stamp < init_time_) return false;
    Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyr = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& s : imu_)
      if (s.stamp <= t_end) {
        acc += s.accel;
        gyr += s.gyro;
        ++n;
      }
    acc /= n;
    gyr /= n;
    double gyr_var = 0, acc_var = 0;
    for (const auto& s : imu_)
      if (s.stamp <= t_end) {
        gyr_var += (s.gyro - gyr).squaredNorm();
        acc_var += (s.accel - acc).squaredNorm();
      }
    gyr_var /= n;
    acc_var /= n;
    const bool still = gyr_var < 1e-4 && acc_var < 1e-2 && gyr.norm() < 0.05;
    NavState& x = filter_.x;
    // Roll and pitch from the gravity direction, yaw zero: the world frame is level.
    x.R = Eigen::Quaterniond::FromTwoVectors(acc.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    x.g = Eigen::Vector3d(0, 0, -gravity_);
    x.bg = still ? gyr : Eigen::Vector3d::Zero();
    x.p.setZero();
    x.v.setZero();
    filter_.P.setZero();
    filter_.P.block<3, 3>(0, 0).diagonal().setConstant(still ? 1e-4 : 1e-2);
    filter_.P.block<3, 3>(3, 3).diagonal().setConstant(1e-6);
    filter_.P.block<3, 3>(6, 6).diagonal().setConstant(still ? 1e-4 : 1.0);
    filter_.P.block<3, 3>(9, 9).diagonal().setConstant(still ? 1e-6 : 1e-3);
    filter_.P.block<3, 3>(12, 12).diagonal().setConstant(1e-2);
    filter_.P.block<3, 3>(15, 15).diagonal().setConstant(1e-4);
    t_state_ = t_end;
    while (!imu_.empty() && imu_.front().stamp <= t_end) imu_.pop_front();
    history_.push_back({t_end, pose(x)});
    initialized_ = true;
    if (report_) report_->set("lio_init", {{"still", still}, {"gyro_var", gyr_var}, {"accel_var", acc_var}});
    return true;
  }

  /// Propagates the filter with buffered IMU samples up to t (consuming them).
  void propagateTo(Timestamp t, std::vector<TimedPose>* sweep) {
    Timestamp now = t_state_;
    Eigen::Vector3d gyro = last_gyro_, accel = last_accel_;
    while (!imu_.empty() && imu_.front().stamp <= t) {
      const ImuSample s = imu_.front();
      imu_.pop_front();
      if (s.stamp <= now) continue;
      // Mid-point of the last and this sample over the interval.
      const Eigen::Vector3d g = have_last_ ? 0.5 * (gyro + s.gyro) : s.gyro;
      const Eigen::Vector3d a = have_last_ ? 0.5 * (accel + s.accel) : s.accel;
      filter_.propagate(g, a, toSeconds(s.stamp - now), noise_);
      now = s.stamp;
      gyro = s.gyro;
      accel = s.accel;
      have_last_ = true;
      if (sweep) sweep->push_back({now, pose(filter_.x)});
    }
    if (now < t && have_last_) {  // the rest of the way on the last sample
      filter_.propagate(gyro, accel, toSeconds(t - now), noise_);
      if (sweep) sweep->push_back({t, pose(filter_.x)});
    }
    last_gyro_ = gyro;
    last_accel_ = accel;
  }

  LidarCloud::Ptr deskew(const LidarScan& scan, const std::vector<TimedPose>& sweep) const {
    auto cloud = std::make_shared<LidarCloud>(*scan.cloud);
    auto T_W_L_at = [&](Timestamp t) -> Eigen::Isometry3d {
      auto hi = std::lower_bound(sweep.begin(), sweep.end(), t, [](const TimedPose& p, Timestamp x) { return p.t < x; });
      if (hi == sweep.end()) return sweep.back().T * T_I_L_;
      if (hi == sweep.begin()) return hi->T * T_I_L_;
      const auto lo = std::prev(hi);
      return interpolatePose(lo->T, hi->T, static_cast<double>(t - lo->t) / static_cast<double>(hi->t - lo->t)) * T_I_L_;
    };
    deskewInPlace(*cloud, scan.stamp, sweep.back().T * T_I_L_, T_W_L_at);
    return cloud;
  }

  /// One point per `scan_voxel` cell, in frame I (at the scan end).
  std::vector<Eigen::Vector3d> downsample(const LidarCloud& cloud) const {
    // A flat table sized for the scan, not a node per point (32 768 of them a scan).
    std::size_t slots = 1024;
    while (slots < 2 * cloud.points.size()) slots *= 2;
    FlatKeyTable<std::uint8_t> seen(slots, 50);
    std::vector<Eigen::Vector3d> out;
    const double inv = 1.0 / scan_voxel_;
    for (const auto& q : cloud.points) {
      const auto cell = [inv](float v) { return static_cast<std::int64_t>(std::floor(v * inv)); };
      const std::uint64_t key = spatialKey(cell(q.x), cell(q.y), cell(q.z));
      bool fresh = false;
      seen.findOrInsert(key, [] { return std::uint8_t{1}; }, &fresh);
      if (fresh) out.push_back(T_I_L_ * q.getVector3fMap().cast<double>());
    }
    return out;
  }

  /// Iterated update; false when there were too few correspondences. Planes are searched
  /// in the first two iterations and kept after that (the pose no longer moves much).
  bool update(const std::vector<Eigen::Vector3d>& pts_I, const NavState& prior) {
    const Cov18 P_inv = filter_.P.inverse();
    NavState x = filter_.x;
    Eigen::Matrix<double, 18, 18> A = P_inv;
    bool ok = false;
    const double w = 1.0 / (sigma_ * sigma_);
    planes_.resize(pts_I.size());
    candidates_.reset(pts_I.size());
    for (int it = 0; it < max_iterations_; ++it) {
      Linearization lin;
      const bool search = it < 2;
      for (std::size_t i = 0; i < pts_I.size(); ++i) {
        const Eigen::Vector3d& pI = pts_I[i];
        const Eigen::Vector3d pw = x.R * pI + x.p;
        LocalPlane& pl = planes_[i];
        if (search) pl.valid = candidates_.fitPlane(map_, i, pw, 1.0, plane_threshold_, pl);
        if (!pl.valid) continue;
        const double z = pl.n.dot(pw) + pl.d;
        if (std::abs(z) > 0.5) continue;
        Eigen::Matrix<double, 1, 6> H;
        H.leftCols<3>() = -pl.n.transpose() * x.R * skew(pI);
        H.rightCols<3>() = pl.n.transpose();
        lin.HtH += H.transpose() * H;
        lin.Htz += H.transpose() * z;
        ++lin.count;
      }
      if (lin.count < min_correspondences_) break;
      ok = true;
      A = P_inv;
      A.topLeftCorner<6, 6>() += w * lin.HtH;
      Vec18 b = P_inv * Ieskf::boxminus(x, prior);
      b.head<6>() += w * lin.Htz;
      const Vec18 dx = -A.ldlt().solve(b);
      x = Ieskf::boxplus(x, dx);
      if (it == 0) checkDegeneracy(lin.HtH);
      if (!search && dx.head<6>().norm() < 1e-4) break;
    }
    if (!ok) return false;
    filter_.x = x;
    filter_.P = A.inverse();
    filter_.P = 0.5 * (filter_.P + filter_.P.transpose());
    return true;
  }

  void checkDegeneracy(const Eigen::Matrix<double, 6, 6>& HtH) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(HtH.bottomRightCorner<3, 3>());
    const auto ev = es.eigenvalues();
    if (ev(0) < 1e-3 * ev(2) && report_) {
      report_->count("odometry.degenerate_scans");
      report_->warnOnce("lio.degenerate", "lio: scans whose geometry constrains the position in fewer than 3 directions (e.g. a single wall); the filter relied on the IMU there");
    }
  }

  void insert(const LidarCloud& cloud_L) {
    const Eigen::Isometry3d T_W_L = pose(filter_.x) * T_I_L_;
    map_.insertEach(cloud_L.points.size(), [&](std::size_t i) -> Eigen::Vector3d { return T_W_L * cloud_L.points[i].getVector3fMap().cast<double>(); });
  }

  /// Pose history for pose(t): the sweep's poses, corrected towards the posterior in
  /// proportion to time, then propagation beyond the scan end on buffered IMU samples.
  void recordHistory(Timestamp t_prev, const NavState& prior, const std::vector<TimedPose>& sweep) {
    const Eigen::Isometry3d correction = pose(filter_.x) * pose(prior).inverse();
    const Eigen::Vector3d w = logSO3(correction.linear());
    while (!history_.empty() && history_.back().t >= t_prev) history_.pop_back();
    const double span = static_cast<double>(t_state_ - t_prev);
    for (const auto& tp : sweep) {
      const double s = span > 0 ? static_cast<double>(tp.t - t_prev) / span : 1.0;
      Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
      C.linear() = expSO3(s * w);
      C.translation() = s * correction.translation();
      history_.push_back({tp.t, C * tp.T});
    }
    // Beyond the scan end (camera frames there): propagate a copy, then restore.
    const Ieskf saved = filter_;
    const Eigen::Vector3d lg = last_gyro_, la = last_accel_;
    const bool hl = have_last_;
    std::deque<ImuSample> pending = imu_;
    std::vector<TimedPose> ahead;
    const Timestamp keep = t_state_;
    if (!imu_.empty()) propagateTo(imu_.back().stamp, &ahead);
    for (const auto& tp : ahead) history_.push_back(tp);
    filter_ = saved;
    imu_ = pending;
    last_gyro_ = lg;
    last_accel_ = la;
    have_last_ = hl;
    t_state_ = keep;
    while (!history_.empty() && history_.front().t < t_state_ - 10 * kNsPerSecond) history_.pop_front();
  }

  Eigen::Isometry3d T_I_L_;
  LocalMap map_;
  CandidateCache candidates_;  ///< the second search of update() reuses the first's lookups
  Ieskf filter_;
  ImuNoise noise_;
  std::deque<ImuSample> imu_;
  std::deque<TimedPose> history_;
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero(), last_accel_ = Eigen::Vector3d::Zero();
  bool have_last_ = false, initialized_ = false, have_imu_ = false;
  Timestamp first_imu_ = 0, last_imu_ = 0, max_extrapolation_ = 0;
  Timestamp t_state_ = 0, init_time_ = 0, first_scan_ = 0;
  double scan_voxel_, sigma_, plane_threshold_, map_radius_, gravity_, gyro_max_, accel_max_;
  int max_iterations_, min_correspondences_;
  std::size_t scans_ = 0;
  std::vector<LocalPlane> planes_;
};

std::vector<ParamSpec> schema() {
  return {
      ParamSpec::real("init_time", 1.0, "IMU data used to initialise gravity and gyro bias [s]").range(0.05, 10),
      ParamSpec::real("scan_voxel", 0.5, "scan downsampling for registration [m]").range(0.05, 5),
      ParamSpec::real("map_resolution", 0.3, "one map point per cell of this size [m]").range(0.05, 5),
      ParamSpec::real("map_radius", 150.0, "map cells farther than this from the sensor are dropped [m]").range(5, 10000),
      ParamSpec::integer("max_iterations", 4, "iterations of the filter update per scan").range(1, 20),
      ParamSpec::real("point_noise", 0.03, "point-to-plane residual standard deviation [m]").range(1e-4, 1),
      ParamSpec::real("plane_threshold", 0.1, "largest neighbour distance from a fitted plane [m]").range(0.001, 1),
      ParamSpec::integer("min_correspondences", 50, "fewer plane matches: the scan is not registered (IMU only)").range(3, 100000),
      ParamSpec::real("gyro_noise", 0.005, "gyroscope noise density [rad/s/sqrt(Hz)]").range(0, 10),
      ParamSpec::real("accel_noise", 0.05, "accelerometer noise density [m/s^2/sqrt(Hz)]").range(0, 100),
      ParamSpec::real("gyro_bias_noise", 1e-4, "gyroscope bias random walk [rad/s^2/sqrt(Hz)]").range(0, 1),
      ParamSpec::real("accel_bias_noise", 1e-3, "accelerometer bias random walk [m/s^3/sqrt(Hz)]").range(0, 10),
      ParamSpec::real("gravity", 9.81, "gravity magnitude [m/s^2]").range(9.7, 9.9),
      ParamSpec::real("gyro_saturation", 34.9, "rates at or beyond this are counted as saturated [rad/s]").range(0.1, 1000),
      ParamSpec::real("accel_saturation", 156.0, "specific force at or beyond this is counted as saturated [m/s^2]").range(1, 10000),
      ParamSpec::real("max_extrapolation", 0.5, "scans farther than this from every IMU sample are skipped [s]").range(0.01, 10)};
}

}  // namespace

SEMESH_PLUGIN(LioOdometry, "lio", semesh::StageKind::Odometry,
              "tightly coupled LiDAR-inertial odometry (iterated error-state Kalman filter, FAST-LIO2 style)", schema)
