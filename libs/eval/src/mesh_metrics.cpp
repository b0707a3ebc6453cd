#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/spatial_key.hpp"
#include "pcl_cloud.hpp"
#include "semesh/eval/surface_distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <random>
#include <sstream>
#include <unordered_set>

#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "semesh/util/numeric.hpp"
#include "semesh/util/pcd_check.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::eval {

std::vector<SamplePoint> sampleMeshByArea(const SemanticMesh& mesh, std::size_t n, std::uint64_t seed) {
  std::vector<SamplePoint> out;
  if (mesh.faces.empty() || n == 0) return out;
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].getVector3fMap().cast<double>(), b = mesh.vertices[t[1]].getVector3fMap().cast<double>(),
                          c = mesh.vertices[t[2]].getVector3fMap().cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[f] = total;
  }
  if (!(total > 0)) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = u(rng) * total;
    const std::size_t f = std::min<std::size_t>(mesh.faces.size() - 1, std::lower_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin());
    const auto& t = mesh.faces[f];
    // Uniform on the triangle: the square-root trick.
    const double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const Eigen::Vector3f a = mesh.vertices[t[0]].getVector3fMap(), b = mesh.vertices[t[1]].getVector3fMap(), c = mesh.vertices[t[2]].getVector3fMap();
    SamplePoint s;
    s.p = static_cast<float>(1 - r1) * a + static_cast<float>(r1 * (1 - r2)) * b + static_cast<float>(r1 * r2) * c;
    s.label = f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel;
    out.push_back(s);
  }
  return out;
}

std::vector<SamplePoint> loadGroundTruth(const std::string& path, std::size_t n_if_mesh, std::uint64_t seed) {
  const std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::vector<SamplePoint> out;
  if (ext == ".pcd") {
    pcl::PCLPointCloud2 blob;
    loadPcdChecked(path, blob);
    if (static_cast<std::uint64_t>(blob.width) * blob.height == 0) throw DataError(path, "has no points");  // PCL's conversion would index an empty cloud
    bool labelled = false;
    for (const auto& f : blob.fields) labelled |= f.name == "label";
    if (labelled) {
      pcl::PointCloud<pcl::PointXYZL> c;
      pcl::fromPCLPointCloud2(blob, c);
      for (const auto& p : c.points) out.push_back({p.getVector3fMap(), static_cast<std::uint16_t>(p.label)});
    } else {
      pcl::PointCloud<pcl::PointXYZ> c;
      pcl::fromPCLPointCloud2(blob, c);
      for (const auto& p : c.points) out.push_back({p.getVector3fMap(), kNoLabel});
    }
  } else if (ext == ".ply") {
    const PlyData data = readPly(path);
    const PlyElement* faces = data.find("face");
    if (faces && faces->count > 0) return sampleMeshByArea(readSemanticMeshPly(path), n_if_mesh, seed + 1);
    const PlyElement* v = data.find("vertex");
    if (!v) throw DataError(path, "no 'vertex' element");
    for (const char* c : {"x", "y", "z"})
      if (!v->has(c)) throw DataError(path, std::string("vertex property '") + c + "' is missing");
    const auto &x = v->scalars.at("x"), &y = v->scalars.at("y"), &z = v->scalars.at("z");
    const auto label = v->scalars.find("label");
    for (std::size_t i = 0; i < v->count; ++i)
      out.push_back({Eigen::Vector3f(static_cast<float>(x[i]), static_cast<float>(y[i]), static_cast<float>(z[i])),
                     label != v->scalars.end() ? clampTo<std::uint16_t>(label->second[i]) : kNoLabel});
  } else {
    throw DataError(path, "ground truth must be .ply (mesh or points) or .pcd");
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const SamplePoint& s) { return !s.p.allFinite(); }), out.end());
  if (out.empty()) throw DataError(path, "has no finite points");
  return out;
}

namespace {

std::uint64_t voxelKey(const Eigen::Vector3f& p, double voxel) {
  auto c = [&](float v) { return static_cast<std::int64_t>(std::floor(v / voxel)); };
  return spatialKey(c(p.x()), c(p.y()), c(p.z()));
}

}  // namespace

std::vector<SamplePoint> voxelDownsample(const std::vector<SamplePoint>& pts, double voxel) {
  std::unordered_set<std::uint64_t> seen;
  std::vector<SamplePoint> out;
  for (const SamplePoint& s : pts)
    if (seen.insert(voxelKey(s.p, voxel)).second) out.push_back(s);
  return out;
}

std::vector<SamplePoint> keepObservedBy(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double voxel) {
  std::unordered_set<std::uint64_t> occupied;
  for (const SamplePoint& s : reference) occupied.insert(voxelKey(s.p, voxel));
  std::vector<SamplePoint> out;
  const float v = static_cast<float>(voxel);
  for (const SamplePoint& s : pts) {
    bool near = false;
    for (int dz = -1; dz <= 1 && !near; ++dz)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dx = -1; dx <= 1 && !near; ++dx) near = occupied.count(voxelKey(s.p + Eigen::Vector3f(dx * v, dy * v, dz * v), voxel)) > 0;
    if (near) out.push_back(s);
  }
  return out;
}

std::vector<SamplePoint> loadObservedPoints(const std::string& path) {
  std::vector<SamplePoint> pts = loadGroundTruth(path, 0, 1);
  if (pts.empty()) throw DataError(path, "holds no points (the observed points are the ones the sensor hit)");
  return pts;
}

std::vector<SamplePoint> keepWithinRadiusOf(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double radius) {
  std::vector<float> d;
  std::vector<std::uint32_t> nearest;
  nearestNeighbours(pts, reference, d, nearest);
  std::vector<SamplePoint> out;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (d[i] <= radius) out.push_back(pts[i]);
  return out;
}

std::vector<SamplePoint> cropToBox(const std::vector<SamplePoint>& pts, const std::vector<SamplePoint>& reference, double margin) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
  for (const SamplePoint& s : reference) {
    lo = lo.cwiseMin(s.p);
    hi = hi.cwiseMax(s.p);
  }
  lo.array() -= static_cast<float>(margin);
  hi.array() += static_cast<float>(margin);
  std::vector<SamplePoint> out;
  for (const SamplePoint& s : pts)
    if ((s.p.array() >= lo.array()).all() && (s.p.array() <= hi.array()).all()) out.push_back(s);
  return out;
}


void nearestNeighbours(const std::vector<SamplePoint>& query, const std::vector<SamplePoint>& target, std::vector<float>& distance,
                       std::vector<std::uint32_t>& index) {
  distance.assign(query.size(), INFINITY);
  index.assign(query.size(), 0);
  if (target.empty()) return;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(toCloud(target));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, query.size(), 4096), [&](const auto& r) {
    std::vector<int> k(1);
    std::vector<float> d2(1);
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const pcl::PointXYZ q(query[i].p.x(), query[i].p.y(), query[i].p.z());
      if (tree.nearestKSearch(q, 1, k, d2) == 1) {
        distance[i] = std::sqrt(d2[0]);
        index[i] = static_cast<std::uint32_t>(k[0]);
      }
    }
  });
}


ThresholdMetrics metricsAt(const std::vector<float>& d_rec, const std::vector<float>& d_gt, double d_max, double tau) {
  ThresholdMetrics m;
  m.tau = tau;
  auto side = [&](const std::vector<float>& d, double& rmse, double& percent, std::size_t& inliers) {
    std::size_t kept = 0;
    double sum2 = 0;
    inliers = 0;
    for (float x : d) {
      if (!(x <= d_max)) continue;  // the D_max radius filter
      ++kept;
      if (x <= tau) {
        ++inliers;
        sum2 += static_cast<double>(x) * x;
      }
    }
    rmse = inliers ? std::sqrt(sum2 / static_cast<double>(inliers)) : 0.0;
    percent = kept ? 100.0 * static_cast<double>(inliers) / static_cast<double>(kept) : 0.0;
  };
  side(d_rec, m.acc_rmse, m.acc_percent, m.acc_inliers);
  side(d_gt, m.comp_rmse, m.comp_percent, m.comp_inliers);
  m.f1 = m.acc_percent + m.comp_percent > 0 ? 2 * m.acc_percent * m.comp_percent / (m.acc_percent + m.comp_percent) : 0.0;
  return m;
}

DistanceMode distanceModeFromString(const std::string& s) {
  if (s == "points") return DistanceMode::Points;
  if (s == "surface") return DistanceMode::Surface;
  throw std::invalid_argument("distance '" + s + "': expected points or surface");
}

std::optional<SemanticMesh> loadGroundTruthMesh(const std::string& path) {
  if (path.size() < 4 || path.substr(path.size() - 4) != ".ply") return std::nullopt;
  const PlyData data = readPly(path);
  const PlyElement* faces = data.find("face");
  if (!faces || faces->count == 0) return std::nullopt;
  return readSemanticMeshPly(path);
}

namespace {

/// Replaces each nearest-sample distance by the distance to the nearest triangle of
/// `surface`. The nearest sample lies on the surface, so the triangle is searched within
/// that distance (or D_max, whichever is smaller); beyond D_max the sample distance stays
/// (it is discarded either way).
void refineToSurface(const std::vector<SamplePoint>& query, const TriangleSurface& surface, double d_max, std::vector<float>& distance,
                     std::vector<std::uint32_t>* face) {
  if (face) face->assign(query.size(), std::numeric_limits<std::uint32_t>::max());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, query.size(), 2048), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const float bound = std::min(distance[i] * 1.0001f + 1e-6f, static_cast<float>(d_max));
      const TriangleSurface::Hit hit = surface.closest(query[i].p, bound);
      if (hit.distance <= bound) {
        distance[i] = std::min(distance[i], hit.distance);
        if (face) (*face)[i] = hit.face;
      }
    }
  });
}

}  // namespace

MeshEvalResult evaluateMesh(const SemanticMesh& reconstruction, std::vector<SamplePoint> gt, const MeshEvalOptions& o,
                            const SemanticMesh* gt_mesh) {
  if (o.distance == DistanceMode::Surface && (!gt_mesh || gt_mesh->faces.empty()))
    throw Error("surface distances need the ground truth as a mesh (a PLY with faces), not a point cloud");
  MeshEvalResult r;
  r.distance = o.distance;
  std::vector<SamplePoint> rec = sampleMeshByArea(reconstruction, o.samples, o.seed);
  if (rec.empty()) throw Error("the reconstruction has no triangles (or zero area): nothing to evaluate");
  if (o.gt_voxel > 0) gt = voxelDownsample(gt, o.gt_voxel);
  // Accuracy measures to all of the ground truth, completeness only to what was observed.
  std::vector<SamplePoint> gt_observed;
  if (o.observed_gt) {
    gt_observed = keepWithinRadiusOf(gt, *o.observed_gt, o.observed_radius);
    r.gt_points_unobserved = gt.size() - gt_observed.size();
    r.observed_radius = o.observed_radius;
    if (gt_observed.empty()) throw Error("no ground truth lies within " + std::to_string(o.observed_radius) + " m of the observed points: nothing to complete");
  }
  const std::vector<SamplePoint>& gt_complete = o.observed_gt ? gt_observed : gt;
  r.alignment = o.initial;
  if (o.icp) r.alignment = refineWithIcp(rec, gt, o.initial, o.icp_max_correspondence);
  if (!r.alignment.isIdentity()) {
    const Eigen::Matrix3f R = r.alignment.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = r.alignment.topRightCorner<3, 1>().cast<float>();
    for (SamplePoint& s : rec) s.p = R * s.p + t;
  }
  if (o.crop_to_gt_box) rec = cropToBox(rec, gt, o.crop_margin);
  if (o.observed_voxel > 0) rec = keepObservedBy(rec, gt, o.observed_voxel);
  std::vector<std::uint32_t> nn_rec, nn_gt;
  nearestNeighbours(rec, gt, r.d_rec, nn_rec);
  nearestNeighbours(gt_complete, rec, r.d_gt, nn_gt);
  // The ground-truth class of each reconstruction sample: its nearest ground-truth
  // point's, or with surface distances its nearest ground-truth triangle's.
  std::vector<std::uint16_t> rec_gt_label(rec.size(), kNoLabel);
  for (std::size_t i = 0; i < rec.size(); ++i)
    if (!gt.empty()) rec_gt_label[i] = gt[nn_rec[i]].label;
  if (o.distance == DistanceMode::Surface) {
    std::vector<std::uint32_t> face;
    const TriangleSurface gt_surface(*gt_mesh);
    r.gt_faces_skipped = gt_surface.skippedFaces();
    refineToSurface(rec, gt_surface, o.d_max, r.d_rec, &face);
    for (std::size_t i = 0; i < rec.size(); ++i)
      if (face[i] < gt_mesh->face_label.size()) rec_gt_label[i] = gt_mesh->face_label[face[i]];
    SemanticMesh aligned = reconstruction;
    if (!r.alignment.isIdentity()) {
      const Eigen::Matrix3f R = r.alignment.topLeftCorner<3, 3>().cast<float>();
      const Eigen::Vector3f t = r.alignment.topRightCorner<3, 1>().cast<float>();
      for (auto& v : aligned.vertices) v.getVector3fMap() = R * v.getVector3fMap() + t;
    }
    const TriangleSurface rec_surface(aligned);
    r.reconstruction_faces_skipped = rec_surface.skippedFaces();
    refineToSurface(gt_complete, rec_surface, o.d_max, r.d_gt, nullptr);
  }
  r.reconstruction_points = rec.size();
  r.gt_points = gt_complete.size();
  r.at_tau = metricsAt(r.d_rec, r.d_gt, o.d_max, o.tau);
  for (double t : o.thresholds) r.by_threshold.push_back(metricsAt(r.d_rec, r.d_gt, o.d_max, t));
  // Per ground-truth class: a reconstruction sample belongs to its nearest ground-truth
  // point's class.
  bool gt_labelled = false;
  for (const SamplePoint& s : gt) gt_labelled |= s.label != kNoLabel;
  if (gt_labelled) {
    std::map<std::uint16_t, std::pair<std::vector<float>, std::vector<float>>> split;
    for (std::size_t i = 0; i < rec.size(); ++i) split[rec_gt_label[i]].first.push_back(r.d_rec[i]);
    for (std::size_t j = 0; j < gt_complete.size(); ++j) split[gt_complete[j].label].second.push_back(r.d_gt[j]);
    for (const auto& [label, d] : split)
      if (label != kNoLabel) r.by_class[label] = metricsAt(d.first, d.second, o.d_max, o.tau);
    std::size_t agree = 0;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      if (rec[i].label == kNoLabel || !(r.d_rec[i] <= o.tau)) continue;
      ++r.label_compared;
      agree += rec[i].label == rec_gt_label[i];
    }
    if (r.label_compared) r.label_accuracy = 100.0 * static_cast<double>(agree) / static_cast<double>(r.label_compared);
  }
  r.rec = std::move(rec);
  r.gt = o.observed_gt ? std::move(gt_observed) : std::move(gt);
  return r;
}

namespace {

nlohmann::json toJson(const ThresholdMetrics& m) {
  return {{"tau_m", m.tau}, {"acc_rmse_m", m.acc_rmse}, {"acc_percent", m.acc_percent}, {"comp_rmse_m", m.comp_rmse},
          {"comp_percent", m.comp_percent}, {"f1_percent", m.f1}, {"acc_inliers", m.acc_inliers}, {"comp_inliers", m.comp_inliers}};
}

std::string nameOf(const std::map<std::uint16_t, std::string>& names, std::uint16_t label) {
  auto it = names.find(label);
  return it == names.end() ? "class " + std::to_string(label) : it->second;
}

}  // namespace

nlohmann::json MeshEvalResult::toJson(const std::map<std::uint16_t, std::string>& class_names) const {
  nlohmann::json thresholds = nlohmann::json::array(), classes = nlohmann::json::object();
  for (const auto& m : by_threshold) thresholds.push_back(eval::toJson(m));
  for (const auto& [label, m] : by_class) {
    nlohmann::json j = eval::toJson(m);
    j["label"] = label;
    classes[nameOf(class_names, label)] = j;
  }
  nlohmann::json T = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) T.push_back(alignment(i, k));
  nlohmann::json j = {{"reconstruction_points", reconstruction_points}, {"gt_points", gt_points}, {"alignment", T},
                      {"distance", distance == DistanceMode::Surface ? "surface" : "points"},
                      {"at_tau", eval::toJson(at_tau)}, {"thresholds", thresholds}, {"per_class", classes}};
  if (distance == DistanceMode::Surface) {
    j["gt_faces_skipped"] = gt_faces_skipped;
    j["reconstruction_faces_skipped"] = reconstruction_faces_skipped;
  }
  if (observed_radius > 0) {
    j["gt_points_unobserved"] = gt_points_unobserved;
    j["observed_radius_m"] = observed_radius;
  }
  if (label_accuracy >= 0) {
    j["label_accuracy_percent"] = label_accuracy;
    j["label_compared"] = label_compared;
  }
  return j;
}

std::string MeshEvalResult::markdown(const std::map<std::uint16_t, std::string>& class_names) const {
  std::ostringstream o;
  char line[256];
  o << "| tau (m) | Acc. RMSE (cm) | Acc. (%) | Comp. RMSE (cm) | Comp. (%) | F1 (%) |\n|---|---|---|---|---|---|\n";
  for (const auto& m : by_threshold) {
    std::snprintf(line, sizeof line, "| %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", m.tau, 100 * m.acc_rmse, m.acc_percent, 100 * m.comp_rmse,
                  m.comp_percent, m.f1);
    o << line;
  }
  if (!by_class.empty()) {
    std::snprintf(line, sizeof line, "\nPer ground-truth class at tau = %.2f m:\n\n", at_tau.tau);
    o << line << "| class | Acc. RMSE (cm) | Acc. (%) | Comp. RMSE (cm) | Comp. (%) | F1 (%) |\n|---|---|---|---|---|---|\n";
    for (const auto& [label, m] : by_class) {
      std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.2f | %.2f | %.2f |\n", nameOf(class_names, label).c_str(), 100 * m.acc_rmse,
                    m.acc_percent, 100 * m.comp_rmse, m.comp_percent, m.f1);
      o << line;
    }
  }
  if (label_accuracy >= 0) {
    std::snprintf(line, sizeof line, "\nMesh labels: %.2f %% of %zu labelled samples within tau agree with the ground truth's nearest %s.\n",
                  label_accuracy, label_compared, distance == DistanceMode::Surface ? "triangle" : "point");
    o << line;
  }
  return o.str();
}

void writeErrorPly(const std::string& path, const std::vector<SamplePoint>& pts, const std::vector<float>& d, double scale) {
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.comment("semesh eval mesh: samples coloured by nearest-neighbour distance (blue 0, red >= scale)");
  w.element("vertex", pts.size());
  for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
  for (const char* n : {"red", "green", "blue"}) w.property(T::UChar, n);
  w.property(T::Float, "distance");
  w.beginData();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (int k = 0; k < 3; ++k) w.put(pts[i].p[k]);
    const double t = std::clamp(static_cast<double>(d[i]) / scale, 0.0, 1.0);
    w.put(static_cast<std::uint8_t>(255 * t));
    w.put(static_cast<std::uint8_t>(255 * (1 - std::abs(2 * t - 1))));
    w.put(static_cast<std::uint8_t>(255 * (1 - t)));
    w.put(d[i]);
  }
  w.close();
}

}  // namespace semesh::eval
