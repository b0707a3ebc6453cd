#pragma once
// Panoptic quality of a labelled mesh (Kirillov et al., "Panoptic Segmentation", 2019), on
// equal-area surface samples instead of pixels: every sample carries a ground-truth and a
// predicted segment, a segment being (class, instance) for thing classes and the class
// alone for stuff classes. A predicted and a ground-truth segment of the same class match
// when their IoU exceeds 0.5 (so each matches at most one); PQ = sum of the matched IoUs /
// (TP + FP / 2 + FN / 2) = SQ * RQ, per class, then averaged over thing and stuff classes.
// Void: a sample without a ground-truth class is left out of the IoUs, and a predicted
// segment lying mostly in void is no false positive (as the reference implementation,
// panopticapi, does for void pixels). An unlabelled mesh face is void on the predicted
// side: its samples are left out altogether (the label transfer did not reach it), so an
// object counts as missed when its surface carries another class or instance, not when
// it carries none.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "semesh/class_table.hpp"
#include "semesh/mesh.hpp"

namespace semesh::eval {

/// One equal-area sample of the surface: its ground-truth and predicted class and instance
/// (class kNoLabel: void on that side).
struct PanopticSample {
  std::uint16_t gt_class = 0xFFFF, pred_class = 0xFFFF;
  std::uint32_t gt_instance = 0, pred_instance = 0;
  /// False for ground truth the mesh does not reach (panopticSamples' count_unreconstructed):
  /// it counts in its segment's area although nothing predicted it.
  bool reconstructed = true;
};

struct PanopticOptions {
  double match_iou = 0.5;      ///< a match needs more than this IoU (0.5 makes matches unique)
  double whole_share = 0.8;    ///< an object is whole when one predicted instance (thing segment) holds this share of it
  double covering_share = 0.05;  ///< a predicted instance counts towards an object's from this share of it
};

struct PanopticClassResult {
  std::uint16_t id = 0;
  bool thing = false;
  double pq = 0, sq = 0, rq = 0;
  int tp = 0, fp = 0, fn = 0;
};

struct PanopticResult {
  std::vector<PanopticClassResult> classes;  ///< classes with a ground-truth or predicted segment, by id
  double pq = 0, sq = 0, rq = 0;             ///< over all those classes
  double pq_thing = 0, sq_thing = 0, rq_thing = 0;
  double pq_stuff = 0, sq_stuff = 0, rq_stuff = 0;
  int thing_classes = 0, stuff_classes = 0;
  int objects = 0;                 ///< ground-truth thing segments
  double objects_whole = 0;        ///< share of them that one predicted instance holds >= whole_share of
  double instances_per_object = 0; ///< mean number of predicted instances covering >= covering_share of an object
  std::map<std::uint16_t, int> predicted_segments;  ///< per class, thing classes: predicted instances
  std::size_t samples = 0, gt_void = 0, pred_void = 0, unreconstructed = 0;

  nlohmann::json toJson(const ClassTable& classes) const;
  std::string markdown(const ClassTable& classes) const;
};

/// PQ, SQ, RQ per class and averaged; `classes` says which are things.
PanopticResult evaluatePanoptic(const std::vector<PanopticSample>& samples, const ClassTable& classes,
                                const PanopticOptions& options = {});

/// A ground truth or a reconstruction as equal-area samples with class and instance.
struct LabelledSurfaceSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint16_t> classes;
  std::vector<std::uint32_t> instances;
  double area = 0;  ///< the surface they sample [m^2] (0 when given as points)
};

/// `density` samples per m^2, uniformly by area over the faces (each with its face's class
/// and instance); deterministic for a seed.
LabelledSurfaceSamples sampleFaces(const SemanticMesh& mesh, double density, std::uint64_t seed);

/// The ground truth from a PLY: a mesh (sampled at `density`) or points with `label` and
/// `instance` properties (taken as they are: area-uniform samples at `density`, as the
/// simulator's gt_points.ply at its --gt-density).
LabelledSurfaceSamples loadPanopticGroundTruth(const std::string& path, double density, std::uint64_t seed);

/// The samples PQ is computed on: every reconstruction sample (moved into the ground
/// truth's frame by T_gt_est) with the ground truth of its nearest ground-truth sample
/// (void beyond `max_distance`). With `count_unreconstructed`, also every ground-truth
/// sample with no reconstruction within `max_distance`, its prediction void (right for a
/// ground truth of only what the sensor saw; a simulator's whole scene would count every
/// unseen face as missed). Both sides must then be sampled at the same density.
std::vector<PanopticSample> panopticSamples(const LabelledSurfaceSamples& reconstruction, const LabelledSurfaceSamples& gt,
                                            const Eigen::Matrix4d& T_gt_est, double max_distance, bool count_unreconstructed = false);

}  // namespace semesh::eval
