#pragma once
// Mesh accuracy, completeness and F1 against a ground truth (paper section 5.2; METHOD.md
// §6): area-uniform samples, nearest-neighbour distances both ways, a D_max outlier
// radius, inlier RMSE and percentages at thresholds, per class when the ground truth is
// labelled.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "semesh/mesh.hpp"

namespace semesh::eval {

struct SamplePoint {
  Eigen::Vector3f p;
  std::uint16_t label = 0xFFFF;
};

/// n points uniformly by area over the mesh's triangles (each with its face's label);
/// deterministic for a seed.
std::vector<SamplePoint> sampleMeshByArea(const SemanticMesh& mesh, std::size_t n, std::uint64_t seed);

/// The ground truth: a PLY mesh (sampled by area, n points), a PLY point cloud (its
/// `label` property if any) or a PCD cloud, as is.
std::vector<SamplePoint> loadGroundTruth(const std::string& path, std::size_t n_if_mesh, std::uint64_t seed);

/// One point per voxel of edge `voxel` (the first in input order).
std::vector<SamplePoint> voxelDownsample(const std::vector<SamplePoint>& pts, double voxel);

/// Keeps points whose voxel (edge `voxel`) or a neighbour holds a point of `reference`:
/// drops reconstruction where the ground truth saw nothing (Oxford Spires' occupancy filter).
std::vector<SamplePoint> keepObservedBy(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double voxel);

/// The points a sensor hit (a PLY or PCD cloud, e.g. the simulator's gt_observed.ply), for
/// MeshEvalOptions::observed_gt; throws DataError naming the file when it holds none.
std::vector<SamplePoint> loadObservedPoints(const std::string& path);

/// Keeps points with a point of `reference` within `radius` (a k-d tree, exact): the ground
/// truth the sensor observed, given its hits (the simulator's gt_observed.ply).
std::vector<SamplePoint> keepWithinRadiusOf(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double radius);

/// Keeps points inside the axis-aligned box of `reference` grown by `margin`.
std::vector<SamplePoint> cropToBox(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double margin);

/// Nearest-neighbour distance (and index) of every query point among `target` (k-d tree).
void nearestNeighbours(const std::vector<SamplePoint>& query, const std::vector<SamplePoint>& target, std::vector<float>& distance,
                       std::vector<std::uint32_t>& index);

/// ICP (PCL) from `initial`, reconstruction onto ground truth; returns the refined transform.
Eigen::Matrix4d refineWithIcp(const std::vector<SamplePoint>& reconstruction, const std::vector<SamplePoint>& gt,
                              const Eigen::Matrix4d& initial, double max_correspondence);

struct ThresholdMetrics {
  double tau = 0;
  double acc_rmse = 0, acc_percent = 0, comp_rmse = 0, comp_percent = 0, f1 = 0;
  std::size_t acc_inliers = 0, comp_inliers = 0;
};

/// The paper's metrics from the two distance lists: D_max discards, then per tau the
/// inlier RMSE and percentages and F1 (percentages in [0, 100]).
ThresholdMetrics metricsAt(const std::vector<float>& d_rec_to_gt, const std::vector<float>& d_gt_to_rec, double d_max, double tau);

/// How distances are measured: to the other side's nearest sample (the paper's protocol),
/// or to its nearest triangle (exact, without the sampling density's floor; needs meshes).
enum class DistanceMode { Points, Surface };

struct MeshEvalOptions {
  std::size_t samples = 500000;
  std::uint64_t seed = 1;
  double d_max = 1.0;
  double tau = 0.30;
  std::vector<double> thresholds{0.03, 0.05, 0.10, 0.20, 0.30};
  double gt_voxel = 0;          ///< > 0: downsample the ground truth
  bool crop_to_gt_box = false;
  double crop_margin = 0.5;
  double observed_voxel = 0;    ///< > 0: drop reconstruction where the ground truth has no points
  /// Set: completeness counts only ground truth within `observed_radius` of these points
  /// (what the sensor hit); accuracy still measures to the whole ground truth.
  const std::vector<SamplePoint>* observed_gt = nullptr;
  double observed_radius = 0.10;
  Eigen::Matrix4d initial = Eigen::Matrix4d::Identity();
  bool icp = false;
  double icp_max_correspondence = 0.5;
  DistanceMode distance = DistanceMode::Points;
};

struct MeshEvalResult {
  std::size_t reconstruction_points = 0, gt_points = 0;
  /// With observed_gt: ground-truth samples left out as unobserved, and the radius.
  std::size_t gt_points_unobserved = 0;
  double observed_radius = 0;
  DistanceMode distance = DistanceMode::Points;
  /// Surface distances: triangles left out for a non-finite corner (counted, reported).
  std::size_t gt_faces_skipped = 0, reconstruction_faces_skipped = 0;
  Eigen::Matrix4d alignment = Eigen::Matrix4d::Identity();
  ThresholdMetrics at_tau;
  std::vector<ThresholdMetrics> by_threshold;
  std::map<std::uint16_t, ThresholdMetrics> by_class;  ///< at tau, by the ground truth's class
  double label_accuracy = -1;                          ///< -1 when either side has no labels
  std::size_t label_compared = 0;
  // The samples and distances, for error maps and cross-checks.
  std::vector<SamplePoint> rec, gt;
  std::vector<float> d_rec, d_gt;
  nlohmann::json toJson(const std::map<std::uint16_t, std::string>& class_names) const;
  std::string markdown(const std::map<std::uint16_t, std::string>& class_names) const;
};

/// `gt` are the ground truth's points (or samples of its mesh, `gt_mesh`); with
/// DistanceMode::Surface, gt_mesh is required and both directions measure to triangles.
MeshEvalResult evaluateMesh(const SemanticMesh& reconstruction, std::vector<SamplePoint> gt, const MeshEvalOptions& o,
                            const SemanticMesh* gt_mesh = nullptr);

/// The ground truth's mesh when `path` is a PLY with faces; nullopt for point clouds.
std::optional<SemanticMesh> loadGroundTruthMesh(const std::string& path);

/// Parses "points" / "surface"; throws std::invalid_argument naming the value otherwise.
DistanceMode distanceModeFromString(const std::string& s);

/// Points coloured by distance (blue 0 -> red >= scale), with a `distance` property.
void writeErrorPly(const std::string& path, const std::vector<SamplePoint>& pts, const std::vector<float>& d, double scale);

}  // namespace semesh::eval
