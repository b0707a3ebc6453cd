#pragma once
// Label accuracy against per-point ground truth: overall precision (labelled points whose
// class is right) and coverage (labelled points / points inside a camera's view); per
// class the precision of the label (points given it that carry it), its recall among the
// class's in-view points, and the confusion matrix. The labels are the transfer's own, or
// (MapLabels) the ones the finished map gives the same points.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "semesh/class_table.hpp"
#include "semesh/eval/surface_distance.hpp"
#include "semesh/mesh.hpp"
#include "semesh/messages.hpp"
#include "semesh/util/trajectory.hpp"

namespace semesh::eval {

struct LabelMetrics {
  std::size_t scans = 0, points = 0, in_view = 0, labelled = 0, correct = 0;
  /// confusion[gt][predicted] over labelled points.
  std::map<std::uint16_t, std::map<std::uint16_t, std::size_t>> confusion;
  std::map<std::uint16_t, std::size_t> in_view_by_class;
  /// Scans and points the map did not reach (MapLabels only): beyond max_distance of every
  /// face, counted as unlabelled.
  std::size_t off_map = 0;
  double precision() const { return labelled ? static_cast<double>(correct) / labelled : 0.0; }
  double coverage() const { return in_view ? static_cast<double>(labelled) / in_view : 0.0; }
  nlohmann::json toJson(const ClassTable& classes) const;
  std::string toText(const ClassTable& classes) const;
};

/// The finished map's label at a scan's point: the point goes into the map's frame by the
/// run's trajectory (T_W_I at the scan's end, as `semesh run` writes it) and T_I_L, and takes
/// the class of the nearest mesh face within `max_distance` (none beyond). This is what a
/// user of the mesh gets for that surface, after the map fused every view of it.
class MapLabels {
 public:
  MapLabels(const SemanticMesh& mesh, std::vector<StampedPose> trajectory, const Eigen::Isometry3d& T_I_L, float max_distance);
  /// T_W_L of the scan whose deskewed points are expressed at `end`; none outside the trajectory.
  std::optional<Eigen::Isometry3f> scanPose(Timestamp end) const;
  std::uint16_t labelAt(const Eigen::Vector3f& p_W) const;

 private:
  std::vector<std::uint16_t> face_label_;
  TriangleSurface surface_;
  PoseTrack trajectory_;
  Eigen::Isometry3d T_I_L_;
  float max_distance_;
};

/// Reads every `<scan_stamp_ns>.pcd` in `labelled_dir` (written by direct_projection with
/// write_labelled) and the simulator's `gt_labels/<scan_stamp_ns>.bin` in `gt_dir`; a point
/// is matched to its ground truth by ring and firing column (t_ns / column period).
/// `columns` and `rate_hz` describe the LiDAR (read from gt_dir/../recording.json if 0).
/// With `map`, each point is scored with the map's label instead of the transfer's (the
/// in-view set stays the transfer's: points a camera saw).
LabelMetrics evaluateLabels(const std::string& labelled_dir, const std::string& gt_dir, int columns = 0, double rate_hz = 0,
                            const MapLabels* map = nullptr);

}  // namespace semesh::eval
