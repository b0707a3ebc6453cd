#pragma once
// Label islands: a class that holds only a few connected surface voxels, surrounded by
// other classes, is withdrawn from them before the final mesh.
//
// Why: a wrong-class mask segment, or a mask that bleeds onto a neighbour, leaves a
// handful of voxels where it was the only vote (a door label on a column's edge, stairs
// on the floor). Each such island is a false object or a false stuff class in the mesh
// and a prim in the USD; in panoptic quality one of three voxels costs its class as much as
// a missed object. Segmentation post-processing drops segments below a minimum area for
// the same reason; here it is done on the map, where the area is the surface's, not a
// view's. An island's voxels lose that class's votes and take the best class left in their
// histogram; a voxel with no other votes takes the class most of its surface neighbours
// outside the island have (its own evidence is none, so it says nothing against them).
//
// Run once on the final map (Integrator::flush): while the map is built, every object is
// an island when first seen. Serial and in block order: the same map gives the same result.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <vector>

#include "band_caster.hpp"
#include "instance_blocks.hpp"
#include "label_histogram.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// The final consolidation's settings (the stage parameters label_island_voxels,
/// min_object_area, min_stuff_area, remainder_folding with fragment_voxels).
struct ConsolidationParams {
  int island_voxels = 10;
  double min_object_area = 0.1, min_stuff_area = 0.2;  ///< [m^2]
  int remainder_min_voxels = -1;                       ///< -1: the remainder is not folded
};

struct IslandResult {
  std::int64_t islands = 0, voxels = 0;
  std::vector<BlockIndex> changed;
};

/// What the final consolidation did: pieces dissolved and their voxels, remainder voxels
/// adopted by an object, and the blocks changed (sorted, unique).
struct Consolidation : IslandResult {
  std::int64_t adopted = 0;
};

class LabelIslands {
 public:
  /// `max_voxels`: a class component of fewer surface voxels is an island (0: off).
  /// `band`: the surface is |sdf| within it. `rule` re-derives a voxel's label from its
  /// histogram. `thing[label]`: the class carries instances.
  LabelIslands(int max_voxels, double band, LabelRule rule, std::vector<std::uint8_t> thing)
      : max_voxels_(max_voxels), band_(band), rule_(std::move(rule)), thing_(std::move(thing)) {}

  /// The final consolidation: the remainder folded (with `remainder_min_voxels` >= 0; see
  /// foldRemainders), the specks dissolved, the remainder folded once more, then the
  /// segments too small for their class dropped (withMinimumAreas). Each step can
  /// leave work for the other (a dissolved piece a speck of the class its voxels fall back
  /// to, a dissolved speck thing surface with no object), hence the second folding.
  Consolidation consolidate(SemanticMap& map, int remainder_min_voxels) {
    Consolidation out;
    auto add = [&](const IslandResult& r) {
      out.islands += r.islands;
      out.voxels += r.voxels;
      out.changed.insert(out.changed.end(), r.changed.begin(), r.changed.end());
    };
    auto fold = [&] {
      if (remainder_min_voxels < 0) return;
      std::int64_t n = 0;
      add(foldRemainders(map, remainder_min_voxels, n));
      out.adopted += n;
    };
    fold();
    add(dissolve(map));
    fold();
    add(dropSmallSegments(map, thin_band_, object_min_area_, stuff_min_area_));
    sortUniqueBlocks(out.changed);
    return out;
  }

  /// consolidate() then also drops segments under these areas (see dropSmallSegments).
  LabelIslands& withMinimumAreas(double thin_band, int object_min_area, int stuff_min_area) {
    thin_band_ = thin_band;
    object_min_area_ = object_min_area;
    stuff_min_area_ = stuff_min_area;
    return *this;
  }

  /// Class components under max_voxels lose their class.
  IslandResult dissolve(SemanticMap& map) {
    IslandResult out;
    if (max_voxels_ <= 0) return out;
    forEachComponent(map, [&](const SemanticVoxel&) { return true; }, [&](const std::vector<Eigen::Vector3i>& c) {
      if (c.size() >= static_cast<std::size_t>(max_voxels_)) return;
      relabel(map, c, out.changed);
      ++out.islands;
      out.voxels += static_cast<std::int64_t>(c.size());
    });
    sortUniqueBlocks(out.changed);
    return out;
  }

  /// Segments too small to be what their class names, by surface area: an object (a thing
  /// class and instance; the class's remainder counts as one) under `object_min_area`, a
  /// stuff class whose whole map surface is under `stuff_min_area` [voxel faces]. Both
  /// are measured in voxels within `thin_band` of the surface (about one voxel face each),
  /// not in the band the islands use, which is three voxels thick: a speck of four mesh
  /// faces holds ten of those. Stuff is judged as a whole class, as image panoptic
  /// post-processing drops a stuff class's pixels below an area: a real floor or flight of
  /// stairs is never that small, while a wrong-class segment's remains are. `islands`
  /// counts the segments, `voxels` their voxels.
  IslandResult dropSmallSegments(SemanticMap& map, double thin_band, int object_min_area, int stuff_min_area) {
    IslandResult out;
    if (object_min_area <= 0 && stuff_min_area <= 0) return out;
    struct Segment {
      std::vector<Eigen::Vector3i> voxels;
      int area = 0;
    };
    std::map<std::uint64_t, Segment> segments;  // class << 32 | instance (0 for stuff); ordered: deterministic
    forEachVoxel(map, [&](const SemanticVoxel& v, const Eigen::Vector3i& g) {
      if (!labelledSurface(v)) return;
      Segment& seg = segments[static_cast<std::uint64_t>(v.label) << 32 | (isThing(v.label) ? v.instance : 0u)];
      seg.voxels.push_back(g);
      seg.area += std::abs(v.sdf) <= thin_band;
    });
    cached_valid_ = false;
    for (const auto& [key, seg] : segments) {
      const int limit = isThing(static_cast<std::uint16_t>(key >> 32)) ? object_min_area : stuff_min_area;
      if (seg.area >= limit) continue;
      relabel(map, seg.voxels, out.changed);
      ++out.islands;
      out.voxels += static_cast<std::int64_t>(seg.voxels.size());
    }
    sortUniqueBlocks(out.changed);
    return out;
  }

  /// Thing surface left without an instance (the class's remainder) after folding: a
  /// connected piece touching an object of its class joins the object it touches most
  /// (ties: the smaller id), whatever its depth (the folding's orphan rounds stop at a few
  /// voxels); a piece touching none, under `min_voxels`, is an island; larger ones stay.
  /// `islands` counts the pieces dissolved, `voxels` their voxels.
  IslandResult foldRemainders(SemanticMap& map, int min_voxels, std::int64_t& adopted) {
    IslandResult out;
    adopted = 0;
    auto remainder = [&](const SemanticVoxel& v) { return v.instance == 0 && v.label < thing_.size() && thing_[v.label]; };
    forEachComponent(map, remainder, [&](const std::vector<Eigen::Vector3i>& c) {
      const std::uint16_t cls = voxelAt(map, c.front())->label;
      std::map<std::uint16_t, int> touching;
      for (const Eigen::Vector3i& g : c)
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const SemanticVoxel* u = voxelAt(map, g + Eigen::Vector3i(dx, dy, dz));
              if (u && labelledSurface(*u) && u->label == cls && u->instance != 0) ++touching[u->instance];
            }
      std::uint16_t best = 0;
      int most = 0;
      for (const auto& [id, count] : touching)
        if (count > most) {
          most = count;
          best = id;
        }
      if (best != 0) {
        for (const Eigen::Vector3i& g : c) {
          voxelAt(map, g)->instance = best;
          out.changed.push_back(blockOf(g));
        }
        adopted += static_cast<std::int64_t>(c.size());
      } else if (c.size() < static_cast<std::size_t>(min_voxels)) {
        relabel(map, c, out.changed);
        ++out.islands;
        out.voxels += static_cast<std::int64_t>(c.size());
      }
    }, /*whole_components=*/true);
    sortUniqueBlocks(out.changed);
    return out;
  }

 private:
  /// Calls `visit` with each connected component (26-neighbours, one label, surface voxels
  /// `in` accepts), in block order. Components are walked whole and marked, so each voxel
  /// is visited once; `visit` gets the first max_voxels_ voxels of a component, or all of
  /// them with `whole`. Components are collected before any is visited (visit may relabel).
  template <typename In, typename Visit>
  void forEachComponent(SemanticMap& map, In&& in, Visit&& visit, bool whole = false) {
    visited_.clear();
    cached_valid_ = false;
    auto member = [&](const SemanticVoxel& v) { return labelledSurface(v) && in(v); };
    std::vector<Eigen::Vector3i> queue;
    std::vector<std::vector<Eigen::Vector3i>> components;
    const std::size_t keep = whole ? SIZE_MAX : static_cast<std::size_t>(std::max(max_voxels_, 1));
    forEachVoxel(map, [&](const SemanticVoxel& v, const Eigen::Vector3i& start) {
      if (!member(v) || !markVisited(start)) return;
      queue.assign(1, start);
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const Eigen::Vector3i c = queue[head];
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const Eigen::Vector3i u = c + Eigen::Vector3i(dx, dy, dz);
              const SemanticVoxel* w = voxelAt(map, u);
              if (w && member(*w) && w->label == v.label && markVisited(u)) queue.push_back(u);
            }
      }
      // Cut at `keep` voxels: dissolve() only needs to know that a component is not small.
      if (queue.size() > keep) queue.resize(keep);
      components.push_back(queue);
    });
    for (const auto& c : components) visit(c);
  }

  /// Calls `fn(voxel, its global index)` for every voxel, in block order (deterministic).
  template <typename Fn>
  static void forEachVoxel(SemanticMap& map, Fn&& fn) {
    std::vector<BlockIndex> blocks = map.blockIndices();
    sortUniqueBlocks(blocks);
    constexpr int n = SemanticMap::kBlockEdge;
    for (const BlockIndex& bi : blocks) {
      const SemanticMap::Block* b = map.find(bi);
      for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x) fn(b->at(x, y, z), Eigen::Vector3i(bi * n + Eigen::Vector3i(x, y, z)));
    }
  }
  bool isThing(std::uint16_t label) const { return label < thing_.size() && thing_[label]; }
  bool labelledSurface(const SemanticVoxel& v) const { return v.label != kNoLabel && v.weight > 0 && std::abs(v.sdf) <= band_; }

  static BlockIndex blockOf(const Eigen::Vector3i& g) {
    constexpr int n = SemanticMap::kBlockEdge;
    return BlockIndex(floorDiv(g.x(), n), floorDiv(g.y(), n), floorDiv(g.z(), n));
  }
  static int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
  static int local(const Eigen::Vector3i& g, const BlockIndex& b) {
    constexpr int n = SemanticMap::kBlockEdge;
    const Eigen::Vector3i l = g - b * n;
    return SemanticMap::Block::linear(l.x(), l.y(), l.z());
  }
  SemanticVoxel* voxelAt(SemanticMap& map, const Eigen::Vector3i& g) {
    const BlockIndex b = blockOf(g);
    if (!(b == cached_index_) || !cached_valid_) {
      cached_index_ = b;
      cached_block_ = map.find(b);
      cached_valid_ = true;
    }
    return cached_block_ ? &cached_block_->voxels[static_cast<std::size_t>(local(g, b))] : nullptr;
  }
  /// True when `g` was not visited before.
  bool markVisited(const Eigen::Vector3i& g) {
    const BlockIndex b = blockOf(g);
    auto& bits = visited_[b];
    const int l = local(g, b);
    const std::uint64_t bit = 1ull << (l & 63);
    std::uint64_t& word = bits[static_cast<std::size_t>(l >> 6)];
    if (word & bit) return false;
    word |= bit;
    return true;
  }

  void relabel(SemanticMap& map, const std::vector<Eigen::Vector3i>& island, std::vector<BlockIndex>& changed) {
    const std::uint16_t cls = voxelAt(map, island.front())->label;
    std::vector<SemanticVoxel*> without_votes;
    for (const Eigen::Vector3i& g : island) {
      SemanticVoxel& v = *voxelAt(map, g);
      for (int k = 0; k < kLabelSlots; ++k)
        if (v.hist_label[static_cast<std::size_t>(k)] == cls) {
          v.hist_label[static_cast<std::size_t>(k)] = kNoLabel;
          v.hist_count[static_cast<std::size_t>(k)] = 0;
        }
      bool other_votes = false;
      for (int k = 0; k < kLabelSlots; ++k) other_votes |= v.hist_count[static_cast<std::size_t>(k)] > 0;
      v.label = other_votes ? rule_.labelOf(v) : kNoLabel;
      v.instance = 0;
      if (!other_votes) without_votes.push_back(&v);
      changed.push_back(blockOf(g));
    }
    // Voxels without votes of their own: the most common class of their surface
    // neighbours outside the island (ties: the smaller id), read before any is changed.
    std::vector<std::uint16_t> taken(without_votes.size(), kNoLabel);
    std::size_t k = 0;
    for (const Eigen::Vector3i& g : island) {
      if (k == without_votes.size() || voxelAt(map, g) != without_votes[k]) continue;
      std::map<std::uint16_t, int> around;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const SemanticVoxel* u = voxelAt(map, g + Eigen::Vector3i(dx, dy, dz));
            if (u && labelledSurface(*u) && u->label != cls) ++around[u->label];
          }
      int best = 0;
      for (const auto& [label, count] : around)
        if (count > best) {
          best = count;
          taken[k] = label;
        }
      ++k;
    }
    for (std::size_t i = 0; i < without_votes.size(); ++i) without_votes[i]->label = taken[i];
    // A voxel that now holds a thing class belongs to the object of that class beside it
    // (the most common instance among its neighbours of the class; ties: the smaller id),
    // else to the class's remainder.
    for (const Eigen::Vector3i& g : island) {
      SemanticVoxel& v = *voxelAt(map, g);
      if (v.label == kNoLabel || v.label >= thing_.size() || !thing_[v.label]) continue;
      std::map<std::uint16_t, int> objects;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const SemanticVoxel* u = voxelAt(map, g + Eigen::Vector3i(dx, dy, dz));
            if (u && u != &v && labelledSurface(*u) && u->label == v.label && u->instance != 0) ++objects[u->instance];
          }
      int most = 0;
      for (const auto& [id, count] : objects)
        if (count > most) {
          most = count;
          v.instance = id;
        }
    }
  }

  int max_voxels_;
  double band_;
  double thin_band_ = 0;
  int object_min_area_ = 0, stuff_min_area_ = 0;
  LabelRule rule_;
  std::vector<std::uint8_t> thing_;
  std::unordered_map<BlockIndex, std::array<std::uint64_t, 8>, BlockIndexHash> visited_;
  BlockIndex cached_index_ = BlockIndex::Zero();
  SemanticMap::Block* cached_block_ = nullptr;
  bool cached_valid_ = false;
};

/// The final consolidation on a map of `voxel` m voxels, with its blocks added to
/// `changed` and its counters and time in `report` (when given). The surface is every
/// voxel that can be a face's nearest cell corner (|sdf| up to a cell's diagonal); areas
/// are counted in voxels within half a voxel of it, one per voxel face.
inline void consolidateLabels(SemanticMap& map, double voxel, const ConsolidationParams& p, const LabelRule& rule,
                              const std::vector<std::uint8_t>& thing, BlockIndexSet& changed, RunReport* report) {
  const auto faces = [&](double m2) { return static_cast<int>(std::ceil(m2 / (voxel * voxel))); };
  const Consolidation c = LabelIslands(p.island_voxels, std::sqrt(3.0) * voxel, rule, thing)
                              .withMinimumAreas(0.5 * voxel, faces(p.min_object_area), faces(p.min_stuff_area))
                              .consolidate(map, p.remainder_min_voxels);
  for (const BlockIndex& b : c.changed) changed.insert(b);
  if (!report) return;
  if (c.islands) report->count("integrator.label_islands", c.islands);
  if (c.voxels) report->count("integrator.label_island_voxels", c.voxels);
  if (c.adopted) report->count("integrator.remainder_voxels_adopted", c.adopted);
}

}  // namespace semesh::tsdf
