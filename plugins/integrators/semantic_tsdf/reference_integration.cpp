#include "reference_integration.hpp"

#include <algorithm>
#include <cmath>

#include "label_histogram.hpp"

namespace semesh::tsdf {

void ReferenceIntegration::integrate(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L, SemanticMap& map,
                                     BlockIndexSet& changed, RunReport* report) const {
  // Steps 1 and 2 for every point first: the truncation reads the map as the scan found it.
  std::vector<Ray> rays;
  rays.reserve(points_L.size());
  std::int64_t skipped = 0;
  for (const LabelledPoint& q : points_L.points) {
    Ray ray;
    if (prepare(q, T_W_L, map, ray)) rays.push_back(ray);
    else ++skipped;
  }

  // Step 3: every ray's band, in scan order.
  std::uint64_t updates = 0;
  for (const Ray& ray : rays) updates += castBand(ray, map, changed);

  // Step 4: one vote per hit voxel, among the voxel's labelled points of this scan.
  if (s_.semantics) {
    std::map<std::tuple<int, int, int>, VoxelVote> votes;  // ordered: the same result every run
    for (const Ray& ray : rays) {
      if (ray.label == kNoLabel) continue;
      const VoxelIndex v = map.voxelIndexOf(ray.p);
      VoxelVote& vote = votes.try_emplace({v.x(), v.y(), v.z()}).first->second;
      vote.add(ray.label, ray.range, ray.score, 0);
    }
    for (const auto& [key, vote] : votes) {
      const VoxelVote::Result win = vote.winner();
      double increment = s_.confidence(win.mean_range);  // eq. 2: eta(r), a log-normal in r
      if (s_.use_scores) increment *= win.mean_score;
      if (!(increment > 0)) continue;
      const VoxelIndex v(std::get<0>(key), std::get<1>(key), std::get<2>(key));
      if (admit_ && !admit_(v)) continue;
      addToHistogram(map.voxelAllocating(v), win.label, static_cast<float>(increment), s_.label_rule);
      changed.insert(SemanticMap::blockOf(v));
    }
  }
  if (report) {
    report->count("integrator.voxel_updates", static_cast<std::int64_t>(updates));
    report->count("integrator.points_integrated", static_cast<std::int64_t>(rays.size()));
    if (skipped) report->count("integrator.points_out_of_range", skipped);
  }
}

bool ReferenceIntegration::prepare(const LabelledPoint& q, const Eigen::Isometry3d& T_W_L, const SemanticMap& map, Ray& ray) const {
  const Eigen::Vector3d pL(q.x, q.y, q.z);
  const double r = pL.norm();
  if (!(r >= s_.min_range && r <= s_.max_range)) return false;  // NaN fails too
  const Eigen::Matrix3d R = T_W_L.linear();
  ray.p = R * pL + T_W_L.translation();
  ray.dir = R * (pL / r);
  ray.range = static_cast<float>(r);
  ray.weight = static_cast<float>(observationWeight(s_.weighting, pL.z(), r));
  ray.label = s_.semantics ? q.label : kNoLabel;
  if (s_.facing.contradicts(ray.label, ray.p, T_W_L.translation())) ray.label = kNoLabel;
  const float c = q.confidence;  // a probability; anything else is clamped into [0, 1]
  ray.score = clampedScore(c);
  if (!s_.semantics) {
    ray.mu = ray.behind = static_cast<float>(s_.mu0);
    ray.drop_off = true;
    return true;
  }
  // eq. 3 with the label the map already has at the hit, else the point's own.
  const SemanticVoxel* hit = map.voxel(map.voxelIndexOf(ray.p));
  const std::uint16_t label = hit && hit->label != kNoLabel ? hit->label : ray.label;
  const double f_label = label == kNoLabel ? 1.0 : s_.f_label[label];
  const double f_range = rangeMultiplier(ray.range, s_.range_edges, s_.range_multipliers);
  ray.mu = static_cast<float>(s_.dynamic_truncation ? dynamicTruncation(s_.mu0, f_label, f_range, s_.mu_min, s_.mu_max) : s_.mu0);
  ray.drop_off = label == kNoLabel || s_.drop_off_by_label[label];
  ray.behind = ray.mu;
  if (behind_by_label_ && label != kNoLabel && label < behind_by_label_->size() && (*behind_by_label_)[label])
    ray.behind = std::min(ray.mu, behind_);
  return true;
}

std::uint64_t ReferenceIntegration::castBand(const Ray& ray, SemanticMap& map, BlockIndexSet& changed) const {
  // Amanatides-Woo from a = p - mu dir to b = p + mu dir: t_max is the ray length at which
  // the walk next crosses a voxel face on each axis, t_delta the length between faces.
  // phi, the projective distance (p - centre) . dir of the current voxel's centre, falls
  // by voxel * |dir_k| with each step along axis k.
  // The lattice is the map's: voxel i spans [i, i + 1) * voxel + offset.
  const double mu = ray.mu, voxel = map.voxelSize(), offset = map.gridOffset(), inv = 1.0 / voxel, length = 2.0 * mu;
  const Eigen::Vector3d a = ray.p - mu * ray.dir;
  const VoxelIndex start = ((a.array() - offset) * inv).floor().cast<int>();
  const VoxelIndex end = (((ray.p + mu * ray.dir).array() - offset) * inv).floor().cast<int>();
  int step[3];
  double t_max[3], t_delta[3], dphi[3];
  for (int k = 0; k < 3; ++k) {
    const double d = ray.dir[k];
    step[k] = d > 0 ? 1 : (d < 0 ? -1 : 0);
    const double face = (start[k] + (d > 0 ? 1 : 0)) * voxel + offset;
    t_max[k] = d != 0 ? (face - a[k]) / d : INFINITY;
    t_delta[k] = d != 0 ? voxel / std::abs(d) : INFINITY;
    dphi[k] = voxel * std::abs(d);
  }
  double phi = (ray.p - ((start.cast<double>().array() + 0.5) * voxel + offset).matrix()).dot(ray.dir);
  const FusionParams& rules = ray.drop_off ? s_.rules : s_.rules_without_drop_off;
  // A band holds at most 96 voxels (the optimised walk's buffer; 2 mu_max is far shorter).
  const int max_steps = std::min(95, 3 * (static_cast<int>(length * inv) + 2));
  VoxelIndex v = start;
  std::uint64_t fused = 0;
  // The block of the last fused voxel, looked up (and admitted) once per block entered.
  BlockIndex current(INT32_MIN, INT32_MIN, INT32_MIN);
  SemanticMap::Block* block = nullptr;
  for (int s = 0; s <= max_steps; ++s) {
    if (phi <= mu && phi >= -ray.behind) {
      const BlockIndex b = SemanticMap::blockOf(v);
      if (b != current) {
        current = b;
        block = !admit_ || admit_(v) ? &map.allocate(b) : nullptr;
        if (block) changed.insert(b);
      }
      if (block) {
        const Eigen::Vector3i l = SemanticMap::localOf(v);
        SemanticVoxel& target = block->at(l.x(), l.y(), l.z());
        fuse(target.sdf, target.weight, phi, ray.weight, mu, rules);  // eqs. 4a-4e
        ++fused;
      }
    }
    if (v == end) break;
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[k] > length + 1e-9) break;
    v[k] += step[k];
    t_max[k] += t_delta[k];
    phi -= dphi[k];
  }
  return fused;
}

}  // namespace semesh::tsdf
