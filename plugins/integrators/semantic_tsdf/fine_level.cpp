#include "fine_level.hpp"

#include "label_histogram.hpp"
#include "phase_clock.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace semesh::tsdf {

namespace {

constexpr int kEdge = SemanticMap::kBlockEdge;
constexpr std::size_t kRaysPerChunk = 2048;  ///< the free segments are gathered in chunks of rays

bool blockLess(const BlockIndex& a, const BlockIndex& b) { return std::tie(a.z(), a.y(), a.x()) < std::tie(b.z(), b.y(), b.x()); }

}  // namespace

void FineLevel::integrate(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed,
                          RunReport* report) {
  if (!p_.enabled) return;
  PhaseClock total(report);  // the whole of it, beside its phases
  SemanticMap& fine = map.enableFine();
  const Eigen::Matrix3d R = T_W_L.linear();
  const Eigen::Vector3d t = T_W_L.translation();
  auto world = [&](const LabelledPoint& q, WorldRay& ray) {
    const Eigen::Vector3d pL(q.x, q.y, q.z);
    ray.range = pL.norm();
    if (!(ray.range >= settings_.min_range && ray.range <= settings_.max_range)) return false;  // NaN too
    ray.p = R * pL + t;
    ray.dir = R * (pL / ray.range);
    return true;
  };

  // 1. Where a ray crosses a refined block, the part in front of its band carves free space
  //    and its band is fused there as the coarse level fused it (fine_rays.hpp).
  PhaseClock clock(report);
  if (fine.blockCount() > 0) {
    std::vector<BlockIndex> refined = fine.blockIndices();
    std::sort(refined.begin(), refined.end(), blockLess);
    by_direction_.index(fine, refined, t);
    std::vector<const SemanticMap::Block*> refined_blocks(refined.size());
    for (std::size_t b = 0; b < refined.size(); ++b) refined_blocks[b] = fine.find(refined[b]);
    clock.lap("integrator.fine_level.index");
    const std::size_t n = points_L.size(), chunks = (n + kRaysPerChunk - 1) / kRaysPerChunk;
    std::vector<WorldRay> rays(n);
    std::vector<std::uint8_t> reaches(n, 0);
    std::vector<std::vector<BlockCrossing>> found(chunks);
    const double reach = std::max(settings_.mu0, settings_.mu_max);  // no band is longer
    // The map is only read here (the truncation looks at the hit's fine voxel).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const auto& range) {
      std::vector<BlockCrossing> crossings;
      for (std::size_t c = range.begin(); c != range.end(); ++c) {
        for (std::size_t i = c * kRaysPerChunk; i < std::min(n, (c + 1) * kRaysPerChunk); ++i) {
          const LabelledPoint& q = points_L.points[i];
          WorldRay& ray = rays[i];
          if (!world(q, ray)) continue;
          // Most rays cross no refined block: the rest of the ray's preparation only for those that do.
          crossings.clear();
          by_direction_.forEachCrossing(ray.dir, 0.0, ray.range + reach, [&](std::uint32_t block, double t_in, double t_out) {
            crossings.push_back({block, static_cast<std::uint32_t>(i), t_in, t_out});
          });
          if (crossings.empty()) continue;
          // The hit's fine voxel, if it has one, is in a block the ray crosses: no map lookup.
          const VoxelIndex hv = fine.voxelIndexOf(ray.p);
          const BlockIndex hb = SemanticMap::blockOf(hv);
          const SemanticVoxel* hit = nullptr;
          for (const BlockCrossing& x : crossings)
            if (refined[x.block] == hb) {
              const Eigen::Vector3i l = SemanticMap::localOf(hv);
              hit = &refined_blocks[x.block]->at(l.x(), l.y(), l.z());
            }
          prepare(q, hit, fine.voxelSize(), t, ray);
          const double r = ray.range, mu = ray.mu;
          for (const BlockCrossing& x : crossings) {
            const bool band = x.t_out > r - mu && x.t_in < r + mu;  // the band enters the block
            if (band) reaches[i] = 1;
            if (band || std::min(x.t_out, r - mu) > x.t_in) found[c].push_back(x);
          }
        }
      }
    });
    clock.lap("integrator.fine_level.gather");
    const FineUpdates updates = fuseCrossings(fine, refined, found, rays, t, settings_.rules, settings_.rules_without_drop_off, changed);
    clock.lap("integrator.fine_level.fuse");
    const std::int64_t reaching = voteHits(points_L, rays, reaches, fine, changed);
    clock.lap("integrator.fine_level.votes");
    if (report) {
      report->count("integrator.fine_level_points", reaching);
      report->count("integrator.fine_level_free_space_updates", updates.free_space);
      report->count("integrator.fine_level_band_updates", updates.bands);
    }
  }

  // 2. Refinement where a point of a fine class hits a coarse voxel the map gives one.
  const auto& fine_class = p_.fine_by_label;
  const float band = p_.surface_voxels * static_cast<float>(map.voxelSize());
  // The coarse voxels such points hit, each once (many points share one).
  std::vector<VoxelIndex> hits;
  {
    WorldRay ray;
    for (const LabelledPoint& q : points_L.points)
      if (q.label < fine_class.size() && fine_class[q.label] && world(q, ray)) hits.push_back(map.voxelIndexOf(ray.p));
  }
  std::sort(hits.begin(), hits.end(), blockLess);
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  BlockIndexSet wanted;
  for (const VoxelIndex& v : hits) {
    const SemanticVoxel* hit = map.voxel(v);
    if (!hit || hit->label >= fine_class.size() || !fine_class[hit->label] || hit->weight < p_.min_weight || std::abs(hit->sdf) > band)
      continue;
    // The fine blocks of the voxel's neighbourhood (one coarse voxel around it): its
    // cells and their neighbours are meshed on the fine level only where all of their
    // fine points are observed.
    const BlockIndex lo = SemanticMap::blockOf(2 * v - 2 * VoxelIndex::Ones()), hi = SemanticMap::blockOf(2 * v + 2 * VoxelIndex::Ones());
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x)
          if (!fine.find(BlockIndex(x, y, z))) wanted.insert(BlockIndex(x, y, z));
  }
  clock.lap("integrator.fine_level.select");
  if (wanted.empty()) {
    total.lap("integrator.fine_level");
    return;
  }
  std::vector<BlockIndex> order(wanted.begin(), wanted.end());
  std::sort(order.begin(), order.end(), blockLess);  // the budget cuts the same blocks every run
  std::int64_t made = 0, over_budget = 0;
  for (const BlockIndex& b : order) {
    if (!map.find(coarseOfFineBlock(b))) continue;  // nothing observed there on the coarse level yet
    if (refine(map, b)) {
      changed.insert(coarseOfFineBlock(b));
      ++made;
    } else {
      ++over_budget;
    }
  }
  clock.lap("integrator.fine_level.refine");
  total.lap("integrator.fine_level");
  if (report) {
    if (made) report->count("integrator.fine_level_blocks_refined", made);
    if (over_budget) {
      report->count("integrator.fine_level_refinements_over_budget", over_budget);
      report->warnOnce("integrator.fine_level_budget",
                       "the memory budget stopped the refinement of some blocks to the fine level: they stay at the coarse "
                       "resolution (raise memory_budget_mb)");
    }
  }
}

void FineLevel::prepare(const LabelledPoint& q, const SemanticVoxel* hit, double fine_voxel, const Eigen::Vector3d& origin,
                        WorldRay& ray) const {
  // As the coarse level prepares a point (reference_integration.cpp): eq. 3 with the class
  // the finer level has at the hit, else the point's own; a fine class's band stops
  // behind_voxels behind its hit.
  const double r = ray.range;
  ray.weight = static_cast<float>(observationWeight(settings_.weighting, q.z, ray.range));
  ray.label = pointLabel(q, ray.p, origin);
  const std::uint16_t l = hit && hit->label != kNoLabel ? hit->label : ray.label;
  const double f_label = l == kNoLabel ? 1.0 : settings_.f_label[l];
  ray.mu = static_cast<float>(settings_.dynamic_truncation ? dynamicTruncation(settings_.mu0, f_label, rangeMultiplier(r, settings_.range_edges,
                                                                                                                          settings_.range_multipliers),
                                                                               settings_.mu_min, settings_.mu_max)
                                                           : settings_.mu0);
  ray.drop_off = l == kNoLabel || settings_.drop_off_by_label[l];
  ray.behind = ray.mu;
  if (l != kNoLabel && l < p_.fine_by_label.size() && p_.fine_by_label[l])
    ray.behind = std::min(ray.mu, static_cast<float>(p_.behind_voxels * fine_voxel));
}

std::uint16_t FineLevel::pointLabel(const LabelledPoint& q, const Eigen::Vector3d& p, const Eigen::Vector3d& origin) const {
  const std::uint16_t label = settings_.semantics ? q.label : kNoLabel;
  return settings_.facing.contradicts(label, p, origin) ? kNoLabel : label;
}

std::int64_t FineLevel::voteHits(const LabelledCloud& points_L, const std::vector<WorldRay>& rays, const std::vector<std::uint8_t>& reaches,
                                 SemanticMap& fine, BlockIndexSet& changed) const {
  // The coarse level's step 4 (reference_integration.hpp) for the points whose bands reached
  // a refined block: one vote per hit voxel, among its labelled points of this scan.
  struct Hit {
    VoxelIndex v;
    std::uint32_t ray;
    std::uint16_t label;
  };
  std::vector<Hit> hits;
  std::int64_t reaching = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (!reaches[i]) continue;
    ++reaching;
    const std::uint16_t label = rays[i].label;  // prepared in the gather: the facing check applied
    if (label != kNoLabel) hits.push_back({fine.voxelIndexOf(rays[i].p), static_cast<std::uint32_t>(i), label});
  }
  // By voxel, each voxel's points in scan order.
  std::stable_sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return blockLess(a.v, b.v); });
  for (std::size_t g = 0; g < hits.size();) {
    std::size_t e = g;
    VoxelVote vote;
    for (; e < hits.size() && hits[e].v == hits[g].v; ++e) {
      vote.add(hits[e].label, static_cast<float>(rays[hits[e].ray].range), clampedScore(points_L.points[hits[e].ray].confidence), 0);
    }
    const VoxelIndex v = hits[g].v;
    g = e;
    SemanticMap::Block* block = fine.find(SemanticMap::blockOf(v));
    if (!block) continue;  // only refined blocks are fused into
    const VoxelVote::Result win = vote.winner();
    double increment = settings_.confidence(win.mean_range);  // eq. 2
    if (settings_.use_scores) increment *= win.mean_score;
    if (!(increment > 0)) continue;
    const Eigen::Vector3i l = SemanticMap::localOf(v);
    addToHistogram(block->at(l.x(), l.y(), l.z()), win.label, static_cast<float>(increment), settings_.label_rule);
    changed.insert(coarseOfFineBlock(SemanticMap::blockOf(v)));
  }
  return reaching;
}

namespace {

/// A new fine voxel's class votes: its coarse neighbours' histograms, weighted as its
/// distance is (trilinear). Copying the best-observed neighbour's votes instead gave the
/// wall's history to fine voxels beside a post (railing recall in the map 66 % against 73 %
/// on the development hall). Scaling the sum down, so that the fine voxel's own views
/// decide sooner, changed nothing measurable there.
class StartVotes {
 public:
  void add(const SemanticVoxel& v, double w) {
    for (int k = 0; k < kLabelSlots; ++k) {
      const auto c = v.hist_count[static_cast<std::size_t>(k)];
      const std::uint16_t l = v.hist_label[static_cast<std::size_t>(k)];
      if (c == 0 || l == kNoLabel) continue;
      std::size_t i = 0;
      while (i < n_ && labels_[i] != l) ++i;
      if (i == n_) {
        if (n_ == labels_.size()) continue;  // 8 neighbours x 4 slots at most: never full
        labels_[n_] = l;
        counts_[n_++] = 0;
      }
      counts_[i] += w * c;
    }
  }

  void writeTo(SemanticVoxel& out, const LabelRule& rule) const {
    out.hist_label.fill(kNoLabel);
    out.hist_count.fill(0);
    // The kLabelSlots strongest (ties: the smaller label, so every run keeps the same).
    std::array<std::size_t, 32> order{};
    for (std::size_t i = 0; i < n_; ++i) order[i] = i;
    std::sort(order.begin(), order.begin() + static_cast<long>(n_), [&](std::size_t a, std::size_t b) {
      return counts_[a] != counts_[b] ? counts_[a] > counts_[b] : labels_[a] < labels_[b];
    });
    const std::size_t kept = std::min<std::size_t>(n_, kLabelSlots);
    if (kept == 0) {
      out.label = kNoLabel;
      return;
    }
    // Eight neighbours' counts may add up beyond a slot: then all are scaled, ratios kept.
    const double scale = std::min(1.0, 65535.0 / counts_[order[0]]);
    for (std::size_t k = 0; k < kept; ++k) {
      out.hist_label[k] = labels_[order[k]];
      out.hist_count[k] = static_cast<std::uint16_t>(std::max(1.0, std::round(counts_[order[k]] * scale)));
    }
    out.label = rule.labelOf(out);
  }

 private:
  std::array<std::uint16_t, 32> labels_{};
  std::array<double, 32> counts_{};
  std::size_t n_ = 0;
};

}  // namespace

bool FineLevel::refine(SemanticMap& map, const BlockIndex& fb) {
  SemanticMap& fine = map.enableFine();
  if (p_.max_blocks && map.blockCount() + fine.blockCount() + 1 > p_.max_blocks) return false;
  // Fine point u lies at coarse coordinate u / 2: the block's fine points 8 fb .. 8 fb + 7
  // need the coarse points 4 fb .. 4 fb + 4 on each axis.
  constexpr int kSpan = kEdge / 2 + 1;
  const VoxelIndex first = 4 * fb;
  std::array<const SemanticVoxel*, kSpan * kSpan * kSpan> coarse{};
  for (int z = 0; z < kSpan; ++z)
    for (int y = 0; y < kSpan; ++y)
      for (int x = 0; x < kSpan; ++x) coarse[static_cast<std::size_t>(x + kSpan * (y + kSpan * z))] = map.voxel(first + VoxelIndex(x, y, z));
  SemanticMap::Block& f = fine.allocate(fb);
  for (int z = 0; z < kEdge; ++z)
    for (int y = 0; y < kEdge; ++y)
      for (int x = 0; x < kEdge; ++x) {
        SemanticVoxel& out = f.at(x, y, z);
        // Fine point r (0..7 in the block, per axis) is coarse point r / 2, or halfway
        // between r / 2 and r / 2 + 1 when odd: trilinear weights of 1 or 1/2 per axis.
        const int ox = x & 1, oy = y & 1, oz = z & 1;
        const double w = 1.0 / static_cast<double>(1 << (ox + oy + oz));
        double wsum = 0, sdf = 0, weight = 0;
        const SemanticVoxel* richest = nullptr;
        StartVotes votes;
        for (int dz = 0; dz <= oz; ++dz)
          for (int dy = 0; dy <= oy; ++dy)
            for (int dx = 0; dx <= ox; ++dx) {
              const SemanticVoxel* s = coarse[static_cast<std::size_t>(((x >> 1) + dx) + kSpan * (((y >> 1) + dy) + kSpan * ((z >> 1) + dz)))];
              if (!s || !(s->weight > 0)) continue;
              wsum += w;
              sdf += w * s->sdf;
              weight += w * s->weight;
              votes.add(*s, w);
              if (!richest || s->weight > richest->weight) richest = s;
            }
        if (!richest) continue;
        out = *richest;
        out.sdf = static_cast<float>(sdf / wsum);
        out.weight = std::min(static_cast<float>(weight / wsum), p_.prior_weight);
        votes.writeTo(out, settings_.label_rule);
      }
  return true;
}


}  // namespace semesh::tsdf
