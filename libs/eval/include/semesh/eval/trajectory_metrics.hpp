#pragma once
// Trajectory accuracy as evo computes it: association by timestamp, Umeyama alignment
// (SE(3), Sim(3) or none), absolute trajectory error of the positions, and relative pose
// error over path-length segments. One alignment evo does not have: `Poses`, by the
// positions and the orientations together, for carrying a map into the ground truth's
// frame (alignPoses says why).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "semesh/messages.hpp"

namespace semesh::eval {

enum class Alignment { None, SE3, Sim3, Poses };

/// The alignment a command line or the Python API names ("none", "se3", "sim3", "poses");
/// nullopt for any other name.
inline std::optional<Alignment> alignmentNamed(const std::string& name) {
  if (name == "none") return Alignment::None;
  if (name == "se3") return Alignment::SE3;
  if (name == "sim3") return Alignment::Sim3;
  if (name == "poses") return Alignment::Poses;
  return std::nullopt;
}

struct RpeSegment {
  double length_m = 0;
  std::size_t pairs = 0;
  double trans_rmse_m = 0;        ///< RMSE of the relative translation error (evo_rpe, --delta L --delta_unit m)
  double trans_mean_percent = 0;  ///< mean translation error / L (KITTI style)
  double rot_mean_deg_per_m = 0;  ///< mean rotation error / L
};

struct TrajectoryMetrics {
  std::size_t matched = 0;
  double ate_rmse = 0, ate_mean = 0, ate_median = 0, ate_max = 0;
  double scale = 1.0;
  double path_length = 0;
  double drift_percent = 0;  ///< final position error / path length, after alignment
  std::vector<RpeSegment> rpe;
  Eigen::Isometry3d alignment = Eigen::Isometry3d::Identity();

  nlohmann::json toJson() const;
  std::string toText() const;
};

struct TrajectoryEvalOptions {
  Alignment align = Alignment::SE3;
  double max_time_diff_s = 0.01;  ///< evo's default t_max_diff
  std::vector<double> segments_m{1.0, 5.0, 10.0};
};

/// Pairs each estimated pose with the ground-truth pose closest in time (within
/// max_time_diff), aligns, and computes the metrics. Throws semesh::Error when fewer
/// than 3 poses match.
TrajectoryMetrics evaluateTrajectory(const std::vector<StampedPose>& estimate, const std::vector<StampedPose>& truth,
                                     const TrajectoryEvalOptions& options);

/// Umeyama's least-squares similarity (or rigid) transform mapping `from` onto `to`.
Eigen::Isometry3d umeyama(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to, bool with_scale,
                          double* scale);

/// Each pose's orientation counts in alignPoses as a position spread of this many square
/// metres would.
constexpr double kOrientationWeightM2 = 1.0;

/// The rigid transform A minimising sum |A p_i - q_i|^2 + w sum |R_A R_from_i - R_to_i|_F^2
/// (p, q the poses' positions, w = `orientation_weight_m2`): Umeyama's problem with every
/// pose's orientation as a further term, solved the same way (one SVD). Positions alone
/// leave the rotation about a line free when the path is nearly one (a walk down a
/// corridor or a nave): on a 19 m simulated hall whose positions spread 0.2 m across the
/// line, Umeyama's rotation was 0.58 degrees off about the line, which moves walls 5-10 m
/// away by 5-10 cm, while the estimate's orientations agreed with the truth's to 0.02
/// degrees. Where the positions span the rotation they outweigh the orientations by far
/// (thousands of square metres against one per pose). Needs the estimate and the ground
/// truth to name the same body frame, as comparing their positions already does.
Eigen::Isometry3d alignPoses(const std::vector<Eigen::Isometry3d>& from, const std::vector<Eigen::Isometry3d>& to,
                             double orientation_weight_m2 = kOrientationWeightM2);

}  // namespace semesh::eval
