#include "semesh/eval/panoptic_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <random>
#include <set>
#include <sstream>
#include <unordered_map>

#include "semesh/errors.hpp"
#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/point_types.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::eval {

namespace {

/// A segment: class << 32 | instance (0 for stuff classes).
using SegmentKey = std::uint64_t;
SegmentKey segmentKey(std::uint16_t cls, std::uint32_t instance, bool thing) {
  return static_cast<SegmentKey>(cls) << 32 | (thing ? instance : 0u);
}
std::uint16_t classOf(SegmentKey k) { return static_cast<std::uint16_t>(k >> 32); }

struct PairHash {
  std::size_t operator()(const std::pair<SegmentKey, SegmentKey>& p) const noexcept {
    return std::hash<SegmentKey>{}(p.first * 0x9E3779B97F4A7C15ULL ^ p.second);
  }
};

struct Accumulator {
  double iou_sum = 0;
  int tp = 0, fp = 0, fn = 0;
};

void average(const std::vector<PanopticClassResult>& rows, int want /*-1 all, 0 stuff, 1 thing*/, double& pq, double& sq, double& rq,
             int& n) {
  pq = sq = rq = 0;
  n = 0;
  for (const PanopticClassResult& r : rows) {
    if (want >= 0 && r.thing != (want == 1)) continue;
    pq += r.pq;
    sq += r.sq;
    rq += r.rq;
    ++n;
  }
  if (n) {
    pq /= n;
    sq /= n;
    rq /= n;
  }
}

}  // namespace

PanopticResult evaluatePanoptic(const std::vector<PanopticSample>& samples, const ClassTable& classes, const PanopticOptions& o) {
  auto isThing = [&](std::uint16_t cls) {
    const ClassInfo* c = classes.find(cls);
    return c && c->is_thing;
  };
  std::unordered_map<SegmentKey, double> gt_area, pred_area, pred_in_void;
  std::unordered_map<std::pair<SegmentKey, SegmentKey>, double, PairHash> overlap;
  PanopticResult r;
  r.samples = samples.size();
  for (const PanopticSample& s : samples) {
    const bool gt_void = s.gt_class == kNoLabel, pred_void = s.pred_class == kNoLabel;
    if (!s.reconstructed) {
      ++r.unreconstructed;
    } else if (pred_void) {
      ++r.pred_void;  // an unlabelled face: no evidence either way
      continue;
    }
    r.gt_void += gt_void;
    const SegmentKey g = segmentKey(s.gt_class, s.gt_instance, isThing(s.gt_class));
    const SegmentKey p = segmentKey(s.pred_class, s.pred_instance, isThing(s.pred_class));
    if (!gt_void) gt_area[g] += 1;
    if (!pred_void) pred_area[p] += 1;
    if (!gt_void && !pred_void) overlap[{g, p}] += 1;
    if (gt_void && !pred_void) pred_in_void[p] += 1;
  }

  // Matches: same class and IoU above the threshold (unique at 0.5: two segments cannot
  // both cover more than half of a third). The void part of a prediction is not its area.
  std::map<std::uint16_t, Accumulator> per_class;
  std::set<SegmentKey> gt_matched, pred_matched;
  for (const auto& [pair, inter] : overlap) {
    const auto& [g, p] = pair;
    if (classOf(g) != classOf(p)) continue;
    const double uni = gt_area[g] + pred_area[p] - inter - pred_in_void[p];
    const double iou = inter / uni;
    if (!(iou > o.match_iou)) continue;
    Accumulator& a = per_class[classOf(g)];
    a.iou_sum += iou;
    ++a.tp;
    gt_matched.insert(g);
    pred_matched.insert(p);
  }
  for (const auto& [g, area] : gt_area)
    if (!gt_matched.count(g)) ++per_class[classOf(g)].fn;
  for (const auto& [p, area] : pred_area) {
    if (pred_matched.count(p)) continue;
    if (pred_in_void[p] / area > 0.5) continue;  // mostly where the ground truth has no class
    ++per_class[classOf(p)].fp;
  }
  for (const auto& [cls, a] : per_class) {
    PanopticClassResult row;
    row.id = cls;
    row.thing = isThing(cls);
    row.tp = a.tp;
    row.fp = a.fp;
    row.fn = a.fn;
    const double denominator = a.tp + 0.5 * a.fp + 0.5 * a.fn;
    row.pq = denominator > 0 ? a.iou_sum / denominator : 0;
    row.sq = a.tp ? a.iou_sum / a.tp : 0;
    row.rq = denominator > 0 ? a.tp / denominator : 0;
    r.classes.push_back(row);
  }
  int n = 0;
  average(r.classes, -1, r.pq, r.sq, r.rq, n);
  average(r.classes, 1, r.pq_thing, r.sq_thing, r.rq_thing, r.thing_classes);
  average(r.classes, 0, r.pq_stuff, r.sq_stuff, r.rq_stuff, r.stuff_classes);

  // Objects: how much of each ground-truth thing the largest predicted segment holds, and
  // how many predicted segments share it.
  std::unordered_map<SegmentKey, std::pair<double, int>> best_and_count;
  for (const auto& [pair, inter] : overlap) {
    const auto& [g, p] = pair;
    if (!isThing(classOf(g)) || !isThing(classOf(p))) continue;  // an object is held by predicted instances
    const double share = inter / gt_area[g];
    auto& [best, count] = best_and_count[g];
    best = std::max(best, share);
    if (share >= o.covering_share) ++count;
  }
  int whole = 0, covering = 0;
  for (const auto& [g, area] : gt_area) {
    if (!isThing(classOf(g))) continue;
    ++r.objects;
    const auto it = best_and_count.find(g);
    if (it == best_and_count.end()) continue;
    whole += it->second.first >= o.whole_share;
    covering += it->second.second;
  }
  if (r.objects) {
    r.objects_whole = static_cast<double>(whole) / r.objects;
    r.instances_per_object = static_cast<double>(covering) / r.objects;
  }
  for (const auto& [p, area] : pred_area)
    if (isThing(classOf(p))) ++r.predicted_segments[classOf(p)];
  return r;
}

nlohmann::json PanopticResult::toJson(const ClassTable& table) const {
  nlohmann::json rows = nlohmann::json::array();
  for (const PanopticClassResult& c : classes)
    rows.push_back({{"id", c.id}, {"name", table.nameOf(c.id)}, {"thing", c.thing}, {"pq", c.pq}, {"sq", c.sq}, {"rq", c.rq},
                    {"tp", c.tp}, {"fp", c.fp}, {"fn", c.fn}});
  nlohmann::json segments = nlohmann::json::object();
  for (const auto& [id, n] : predicted_segments) segments[table.nameOf(id)] = n;
  return {{"pq", pq}, {"sq", sq}, {"rq", rq},
          {"thing", {{"pq", pq_thing}, {"sq", sq_thing}, {"rq", rq_thing}, {"classes", thing_classes}}},
          {"stuff", {{"pq", pq_stuff}, {"sq", sq_stuff}, {"rq", rq_stuff}, {"classes", stuff_classes}}},
          {"objects", objects}, {"objects_whole", objects_whole}, {"instances_per_object", instances_per_object},
          {"predicted_instances_per_class", segments}, {"samples", samples}, {"gt_void", gt_void}, {"pred_void", pred_void}, {"unreconstructed", unreconstructed},
          {"classes", rows}};
}

std::string PanopticResult::markdown(const ClassTable& table) const {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << "| | PQ | SQ | RQ | classes |\n|---|---|---|---|---|\n"
    << "| all | " << pq << " | " << sq << " | " << rq << " | " << classes.size() << " |\n"
    << "| things | " << pq_thing << " | " << sq_thing << " | " << rq_thing << " | " << thing_classes << " |\n"
    << "| stuff | " << pq_stuff << " | " << sq_stuff << " | " << rq_stuff << " | " << stuff_classes << " |\n\n";
  s.precision(1);
  s << "Thing objects: " << objects << "; whole (one predicted instance holds >= 80 %): " << 100 * objects_whole
    << " %; predicted instances per object: " << std::setprecision(2) << instances_per_object << "\n\n";
  s.precision(3);
  s << "| class | thing | PQ | SQ | RQ | TP | FP | FN | predicted instances |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const PanopticClassResult& c : classes) {
    const auto it = predicted_segments.find(c.id);
    s << "| " << table.nameOf(c.id) << " | " << (c.thing ? "yes" : "no") << " | " << c.pq << " | " << c.sq << " | " << c.rq << " | " << c.tp
      << " | " << c.fp << " | " << c.fn << " | " << (it == predicted_segments.end() ? 0 : it->second) << " |\n";
  }
  return s.str();
}

LabelledSurfaceSamples sampleFaces(const SemanticMesh& mesh, double density, std::uint64_t seed) {
  LabelledSurfaceSamples out;
  std::vector<double> cumulative(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].getVector3fMap().cast<double>(), b = mesh.vertices[t[1]].getVector3fMap().cast<double>(),
                          c = mesh.vertices[t[2]].getVector3fMap().cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    out.area += std::isfinite(area) ? area : 0.0;
    cumulative[f] = out.area;
  }
  const auto n = static_cast<std::size_t>(std::llround(out.area * density));
  if (n == 0) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = std::min<std::size_t>(mesh.faces.size() - 1,
                                                std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * out.area) - cumulative.begin());
    const auto& t = mesh.faces[f];
    const double r1 = std::sqrt(u(rng)), r2 = u(rng);  // uniform on the triangle
    const Eigen::Vector3f a = mesh.vertices[t[0]].getVector3fMap(), b = mesh.vertices[t[1]].getVector3fMap(), c = mesh.vertices[t[2]].getVector3fMap();
    out.points.push_back(static_cast<float>(1 - r1) * a + static_cast<float>(r1 * (1 - r2)) * b + static_cast<float>(r1 * r2) * c);
    out.classes.push_back(f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel);
    out.instances.push_back(f < mesh.face_instance.size() ? mesh.face_instance[f] : 0);
  }
  return out;
}

LabelledSurfaceSamples loadPanopticGroundTruth(const std::string& path, double density, std::uint64_t seed) {
  const PlyData data = readPly(path);
  const PlyElement* faces = data.find("face");
  if (faces && faces->count > 0) {
    const SemanticMesh mesh = readSemanticMeshPly(path);
    if (mesh.face_instance.empty()) throw DataError(path, "has no per-face 'instance' property: panoptic quality needs the ground truth's instances");
    return sampleFaces(mesh, density, seed);
  }
  const PlyElement* v = data.find("vertex");
  if (!v) throw DataError(path, "no 'vertex' element");
  for (const char* c : {"x", "y", "z", "label", "instance"})
    if (!v->has(c)) throw DataError(path, std::string("vertex property '") + c + "' is missing (panoptic quality needs class and instance)");
  const auto &x = v->scalars.at("x"), &y = v->scalars.at("y"), &z = v->scalars.at("z"), &label = v->scalars.at("label"),
             &instance = v->scalars.at("instance");
  LabelledSurfaceSamples out;
  for (std::size_t i = 0; i < v->count; ++i) {
    const Eigen::Vector3f p(static_cast<float>(x[i]), static_cast<float>(y[i]), static_cast<float>(z[i]));
    if (!p.allFinite()) continue;
    out.points.push_back(p);
    out.classes.push_back(label[i] >= 0 && label[i] <= 0xFFFF ? static_cast<std::uint16_t>(label[i]) : kNoLabel);
    out.instances.push_back(instance[i] >= 0 && instance[i] <= 4294967295.0 ? static_cast<std::uint32_t>(instance[i]) : 0u);
  }
  if (out.points.empty()) throw DataError(path, "has no finite points");
  return out;
}

std::vector<PanopticSample> panopticSamples(const LabelledSurfaceSamples& rec, const LabelledSurfaceSamples& gt, const Eigen::Matrix4d& T_gt_est,
                                            double max_distance, bool count_unreconstructed) {
  auto asSamples = [](const std::vector<Eigen::Vector3f>& pts, const Eigen::Matrix4f& T) {
    std::vector<SamplePoint> out(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) out[i].p = (T * pts[i].homogeneous()).head<3>();
    return out;
  };
  const std::vector<SamplePoint> rec_gt_frame = asSamples(rec.points, T_gt_est.cast<float>());
  const std::vector<SamplePoint> gt_points = asSamples(gt.points, Eigen::Matrix4f::Identity());
  std::vector<float> d_rec, d_gt;
  std::vector<std::uint32_t> i_rec, i_gt;
  nearestNeighbours(rec_gt_frame, gt_points, d_rec, i_rec);
  if (count_unreconstructed) nearestNeighbours(gt_points, rec_gt_frame, d_gt, i_gt);
  std::vector<PanopticSample> out;
  out.reserve(rec.points.size() + gt.points.size());
  for (std::size_t i = 0; i < rec.points.size(); ++i) {
    PanopticSample s;
    s.pred_class = rec.classes[i];
    s.pred_instance = rec.instances[i];
    if (d_rec[i] <= max_distance) {
      s.gt_class = gt.classes[i_rec[i]];
      s.gt_instance = gt.instances[i_rec[i]];
    }
    out.push_back(s);
  }
  for (std::size_t i = 0; count_unreconstructed && i < gt.points.size(); ++i) {
    if (d_gt[i] <= max_distance) continue;  // reconstructed: its area is counted from the mesh's side
    PanopticSample s;
    s.gt_class = gt.classes[i];
    s.gt_instance = gt.instances[i];
    s.reconstructed = false;
    out.push_back(s);
  }
  return out;
}

}  // namespace semesh::eval
