// Odometry `lidar_odometry`: poses from the LiDAR alone, for recordings without an IMU.
// Each scan end is predicted by a constant-velocity model, the sweep is deskewed by the
// same model, the downsampled scan is registered against a local voxel map within an
// adaptive correspondence gate, the sweep is deskewed again with the registered motion,
// and its points join the map.
#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <unordered_set>

#include "motion_model.hpp"
#include "registration.hpp"
#include "semesh/plugin.hpp"
#include "semesh/spatial_key.hpp"
#include "semesh/util/deskew.hpp"
#include "semesh/util/local_map.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/util/so3.hpp"

namespace {

using namespace semesh;
using namespace semesh::lidar_odometry;

struct TimedPose {
  Timestamp t;
  Eigen::Isometry3d T_W_I;
};

class LidarOdometry : public Odometry {
 public:
  explicit LidarOdometry(const StageInit& init)
      : T_I_L_(init.calibration.T_I_L),
        T_L_I_(T_I_L_.inverse()),
        map_(init.params.getDouble("map_resolution")),
        threshold_(init.params.getDouble("initial_threshold"), init.params.getDouble("min_motion"), init.params.getDouble("min_threshold")) {
    const ParamSet& p = init.params;
    scan_voxel_ = p.getDouble("scan_voxel");
    map_resolution_ = p.getDouble("map_resolution");
    map_radius_ = p.getDouble("map_radius");
    min_range_ = p.getDouble("min_range");
    min_correspondences_ = static_cast<int>(p.getInt("min_correspondences"));
    deskew_ = p.getBool("deskew");
    deskew_rounds_ = static_cast<int>(p.getInt("deskew_rounds"));
    fine_threshold_ = p.getDouble("fine_threshold");
    max_extrapolation_ = fromSeconds(p.getDouble("max_extrapolation"));
    RegistrationSettings rs;
    rs.max_iterations = static_cast<int>(p.getInt("max_iterations"));
    rs.convergence = p.getDouble("convergence");
    rs.flatness = p.getDouble("plane_threshold");
    method_ = p.getString("registration");
    registration_ = method_ == "gicp" ? makeGicp(rs, p.getDouble("gicp_target_radius")) : makePointToPlane(rs);
    coarse_resolution_ = p.getDouble("coarse_resolution");
    if (coarse_resolution_ > 0) {
      RegistrationSettings cs = rs;
      cs.flatness = 0.1 * coarse_resolution_;
      cs.neighbourhood = 3 * coarse_resolution_;
      coarse_registration_ = makePointToPlane(cs);
      coarse_map_ = std::make_unique<LocalMap>(coarse_resolution_);
    }
  }

  void addImu(const ImuSample&) override {}  // a LiDAR-only odometry: IMU samples are not used

  bool processScan(const LidarScan& scan, OdometryOutput& out) override {
    if (scan.cloud->empty()) return false;
    std::int32_t last = 0;
    for (const auto& q : scan.cloud->points) last = std::max(last, q.t_ns);
    const Timestamp t_end = scan.stamp + last;
    if (motion_.hasPose() && t_end <= motion_.lastStamp()) return false;  // an old scan: nothing to do

    Eigen::Isometry3d T_W_L;
    LidarCloud::Ptr deskewed;
    if (!motion_.hasPose()) {
      // The first scan fixes the world: its IMU frame (the LiDAR frame without an extrinsic).
      T_W_L = T_I_L_;
      deskewed = std::make_shared<LidarCloud>(*scan.cloud);
      first_scan_ = scan;
    } else {
      const std::optional<Eigen::Isometry3d> registered = registerScan(scan, t_end, deskewed);
      if (!registered) {
        // Too little structure to register: the motion model carries the scan.
        if (report_) {
          report_->count("odometry.scans_unregistered");
          report_->warnOnce("lidar_odometry.unregistered", "lidar_odometry: scans with fewer than min_correspondences plane matches were "
                                                           "placed by the constant-velocity prediction alone (see counters)");
        }
        T_W_L = motion_.at(t_end);
        deskewed = deskew(scan, t_end, motion_);
      } else {
        T_W_L = *registered;
        if (scans_ == 1 && deskew_) redoFirstScan(t_end, T_W_L);
      }
    }
    insert(*deskewed, T_W_L);
    motion_.update(t_end, T_W_L);
    history_.push_back({t_end, T_W_L * T_L_I_});
    while (history_.size() > 2 && history_.front().t < t_end - 10 * kNsPerSecond) history_.pop_front();
    if (++scans_ % 50 == 0) {
      map_.prune(T_W_L.translation(), map_radius_);
      if (coarse_map_) coarse_map_->prune(T_W_L.translation(), map_radius_);
    }
    out.stamp = t_end;
    out.T_W_I = T_W_L * T_L_I_;
    out.deskewed = deskewed;
    return true;
  }

  std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const override {
    if (history_.empty() || t < history_.front().t) return std::nullopt;
    if (t > history_.back().t) {
      // Camera frames just after the last scan end: the motion model's extrapolation.
      if (t - history_.back().t > max_extrapolation_) return std::nullopt;
      return motion_.at(t) * T_L_I_;
    }
    auto hi = std::lower_bound(history_.begin(), history_.end(), t, [](const TimedPose& p, Timestamp x) { return p.t < x; });
    if (hi->t == t || hi == history_.begin()) return hi->T_W_I;
    auto lo = std::prev(hi);
    return interpolatePose(lo->T_W_I, hi->T_W_I, static_cast<double>(t - lo->t) / static_cast<double>(hi->t - lo->t));
  }

  void finish() override {
    if (report_)
      report_->set("lidar_odometry", {{"registration", method_},
                                      {"map_points", map_.size()},
                                      {"correspondence_threshold_m", threshold_.value()},
                                      {"threshold_samples", threshold_.samples()},
                                      {"mean_iterations", scans_ > 1 ? static_cast<double>(iterations_) / static_cast<double>(scans_ - 1) : 0.0}});
  }

 private:
  /// The scan end's pose (none: too few correspondences); `deskewed` receives the sweep
  /// moved to it. Deskewing needs the
  /// motion and registering needs a deskewed sweep: starting from the constant-velocity
  /// prediction, each round deskews with the motion from the last pose to the latest
  /// registered one, and registers again from there. A hand-held sensor's rotation rate
  /// changes by tens of degrees per second within a scan, so the prediction's sweep is
  /// wrong by a degree; the second round's is wrong by the motion's curvature only.
  std::optional<Eigen::Isometry3d> registerScan(const LidarScan& scan, Timestamp t_end, LidarCloud::Ptr& deskewed) {
    const Eigen::Isometry3d predicted = motion_.at(t_end);
    const std::vector<std::size_t> sample = sampleForRegistration(*scan.cloud);
    ConstantVelocity sweep = motion_;
    Eigen::Isometry3d T_W_L = predicted;
    bool registered = false;
    for (int round = 0; round < (deskew_ ? deskew_rounds_ : 1); ++round) {
      const std::vector<Eigen::Vector3d> pts = movedToEnd(scan, sample, t_end, sweep);
      // The first round reaches far (the coarse map, the adaptive gate); the later ones
      // start within centimetres and take only close matches.
      const bool coarse = round == 0 && coarse_map_ && !coarse_map_->empty();
      const double gate = round == 0 ? threshold_.value() : std::min(threshold_.value(), fine_threshold_);
      const RegistrationResult r = coarse ? coarse_registration_->align(pts, *coarse_map_, T_W_L, gate) : registration_->align(pts, map_, T_W_L, gate, round > 1);
      iterations_ += r.iterations;
      if (r.correspondences < min_correspondences_ || !r.T_W_L.matrix().allFinite()) break;
      if (round == 0 && r.translation_conditioning < 1e-3 && report_) {
        report_->count("odometry.degenerate_scans");
        report_->warnOnce("lidar_odometry.degenerate", "lidar_odometry: scans whose geometry constrains the position in fewer than 3 "
                                                       "directions (e.g. a long featureless corridor); drift along them is likely");
      }
      const Eigen::Isometry3d change = T_W_L.inverse() * r.T_W_L;
      T_W_L = r.T_W_L;
      registered = true;
      sweep = motion_;
      sweep.update(t_end, T_W_L);
      if (round > 0 && change.translation().norm() < 1e-3 && Eigen::AngleAxisd(change.linear()).angle() < 1e-4) break;
    }
    if (!registered) return std::nullopt;  // deskewed is left for the caller to set
    threshold_.addSample(predicted, T_W_L, (motion_.lastPose().inverse() * T_W_L).translation().norm(), max_range_);
    deskewed = deskew(scan, t_end, sweep);  // the whole sweep once, with the final motion
    return T_W_L;
  }

  /// The first scan entered the map as it was recorded, before any motion was known; the
  /// map keeps the first point of each cell, so its distortion (a degree of rotation for
  /// a hand-held sensor) would stay in the map for good. Once the second scan gives the
  /// motion, the first is deskewed with it and the map is made again from both.
  void redoFirstScan(Timestamp t_end, const Eigen::Isometry3d& T_W_L) {
    ConstantVelocity first_motion = motion_;
    first_motion.update(t_end, T_W_L);
    std::int32_t last = 0;
    for (const auto& q : first_scan_.cloud->points) last = std::max(last, q.t_ns);
    const LidarCloud::Ptr first = deskew(first_scan_, first_scan_.stamp + last, first_motion);
    map_ = LocalMap(map_resolution_);
    if (coarse_map_) coarse_map_ = std::make_unique<LocalMap>(coarse_resolution_);
    insert(*first, motion_.lastPose());
    first_scan_ = LidarScan{};  // done with it
  }

  void insert(const LidarCloud& cloud_L, const Eigen::Isometry3d& T_W_L) {
    for (const auto& q : cloud_L.points) {
      const Eigen::Vector3d p = T_W_L * q.getVector3fMap().cast<double>();
      map_.insert(p);
      if (coarse_map_) coarse_map_->insert(p);
    }
  }

  /// Every point moved to the scan end by `model` (no-op with deskew off).
  LidarCloud::Ptr deskew(const LidarScan& scan, Timestamp t_end, const ConstantVelocity& model) const {
    auto cloud = std::make_shared<LidarCloud>(*scan.cloud);
    if (deskew_) deskewInPlace(*cloud, scan.stamp, model.at(t_end), [&](Timestamp t) { return model.at(t); });
    return cloud;
  }

  /// The points registration uses: one per `scan_voxel` cell of the recorded sweep
  /// (chosen once: deskewing moves points by centimetres, not cells), nearer points than
  /// `min_range` (the platform) left out.
  std::vector<std::size_t> sampleForRegistration(const LidarCloud& cloud) {
    std::unordered_set<std::uint64_t> seen;
    std::vector<std::size_t> out;
    const double inv = 1.0 / scan_voxel_;
    const double min_sq = min_range_ * min_range_;
    double far_sq = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d p = cloud[i].getVector3fMap().cast<double>();
      const double r2 = p.squaredNorm();
      if (!std::isfinite(r2) || r2 < min_sq) continue;
      far_sq = std::max(far_sq, r2);
      const auto cell = [inv](double v) { return static_cast<std::int64_t>(std::floor(v * inv)); };
      if (seen.insert(spatialKey(cell(p.x()), cell(p.y()), cell(p.z()))).second) out.push_back(i);
    }
    max_range_ = std::max(max_range_, std::sqrt(far_sq));
    return out;
  }

  /// The sampled points moved to the scan end by `model` (as recorded with deskew off).
  std::vector<Eigen::Vector3d> movedToEnd(const LidarScan& scan, const std::vector<std::size_t>& sample, Timestamp t_end,
                                          const ConstantVelocity& model) const {
    std::vector<Eigen::Vector3d> out;
    out.reserve(sample.size());
    const Eigen::Isometry3d T_end_W = model.at(t_end).inverse();
    for (const std::size_t i : sample) {
      const auto& q = (*scan.cloud)[i];
      const Eigen::Vector3d p = q.getVector3fMap().cast<double>();
      out.push_back(deskew_ ? Eigen::Vector3d(T_end_W * (model.at(scan.stamp + q.t_ns) * p)) : p);
    }
    return out;
  }

  Eigen::Isometry3d T_I_L_, T_L_I_;
  LocalMap map_;
  ConstantVelocity motion_;
  AdaptiveThreshold threshold_;
  std::unique_ptr<ScanRegistration> registration_, coarse_registration_;
  std::unique_ptr<LocalMap> coarse_map_;  ///< the first round's wider reach (none: coarse_resolution 0)
  double coarse_resolution_, fine_threshold_;
  std::deque<TimedPose> history_;
  std::string method_;
  LidarScan first_scan_;  ///< kept until the second scan gives the motion to deskew it
  double scan_voxel_, map_resolution_, map_radius_, min_range_, max_range_ = 1.0;
  int min_correspondences_, deskew_rounds_;
  bool deskew_;
  Timestamp max_extrapolation_;
  std::size_t scans_ = 0;
  long long iterations_ = 0;
};

std::vector<ParamSpec> schema() {
  return {
      ParamSpec::text("registration", "point_to_plane", "scan-to-map registration: point_to_plane (own) or gicp (PCL)")
          .oneOf({"point_to_plane", "gicp"}),
      ParamSpec::real("scan_voxel", 0.7, "scan downsampling for registration [m]").range(0.05, 5),
      ParamSpec::real("map_resolution", 0.3, "one map point per cell of this size [m]").range(0.05, 5),
      ParamSpec::real("map_radius", 150.0, "map cells farther than this from the sensor are dropped [m]").range(5, 10000),
      ParamSpec::real("coarse_resolution", 1.0, "first round against a map of this cell size, for its wider reach (0: none) [m]").range(0, 10),
      ParamSpec::integer("max_iterations", 20, "registration iterations per scan").range(1, 100),
      ParamSpec::real("convergence", 1e-4, "registration stops when a step is smaller [m, rad]").range(1e-8, 0.1),
      ParamSpec::real("plane_threshold", 0.1, "largest neighbour distance from a fitted plane [m]").range(0.001, 1),
      ParamSpec::integer("min_correspondences", 50, "fewer matches: the scan is placed by the prediction alone").range(6, 100000),
      ParamSpec::real("initial_threshold", 2.0, "correspondence gate before the prediction error is known [m]").range(0.01, 50),
      ParamSpec::real("fine_threshold", 0.25, "the gate of every round after the first, at most [m]").range(0.01, 10),
      ParamSpec::real("min_threshold", 0.1, "the adaptive gate never falls below this [m]").range(0.001, 10),
      ParamSpec::real("min_motion", 0.1, "scans that moved less do not update the gate [m]").range(0, 10),
      ParamSpec::real("min_range", 0.5, "nearer points are left out of registration (the platform) [m]").range(0, 100),
      ParamSpec::boolean("deskew", true, "move every point to the scan end by the motion model (off for deskewed input)"),
      ParamSpec::integer("deskew_rounds", 3, "deskew-and-register rounds per scan, each with the motion the last found").range(1, 10),
      ParamSpec::real("max_extrapolation", 0.2, "poses asked for this long after the last scan end are extrapolated [s]").range(0, 2),
      ParamSpec::real("gicp_target_radius", 50.0, "gicp only: map points within this of the sensor form the target [m]").range(1, 1000)};
}

}  // namespace

SEMESH_PLUGIN(LidarOdometry, "lidar_odometry", semesh::StageKind::Odometry,
              "LiDAR-only odometry (constant-velocity prediction and deskew, adaptive gate, point-to-plane or GICP against a local map)", schema)
