#pragma once
// Spatial consolidation of map instances: a small instance that touches a larger one of
// its class on the surface is a fragment of it and is folded in; a small instance that
// touches none is dissolved into its class's remainder (instance 0).
//
// Why it is needed beside the tracker's co-occurrence merging: a fragment is born where
// one frame's segment found no instance to match (the rim of a column first seen at an
// image border, a model's mask shifted onto unseen voxels) and it keeps its voxels, since
// instances are sticky. Later segments cover it, but a fragment of a few voxels never holds
// the share of a segment's points that co-occurrence asks for, so it would stay. Folding
// asks the geometry instead: are the two on one connected surface of one class?
//
// Only the surface counts (|sdf| within the instance band, observed voxels): voxels deep in
// the band carry the instance of the surface they belong to and would join everything.
// Pure function of the map: the same map gives the same folds whatever the thread count.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

#include "band_caster.hpp"
#include "instance_blocks.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

struct FragmentParams {
  bool enabled = true;
  int fragment_voxels = 40;     ///< an instance with fewer surface voxels is folded into a touching larger one
  double fragment_share = 0.2;  ///< ... and so is one smaller than this share of the one it touches most
  int min_voxels = 8;           ///< an instance this small touching none of its class is dissolved
  int every_scans = 20;         ///< how often the map is consolidated while it is built (and once at the end)
  int touch_voxels = 8;         ///< two instances of a class touching over this many voxel pairs, never seen apart, are one
  int orphan_rounds = 3;        ///< voxels an object's instance reaches into instance-less surface of its class
};

/// Surface voxels per instance and surface contacts between instances of one class.
struct InstanceSurfaceStats {
  struct Instance {
    std::uint32_t voxels = 0;
    std::uint16_t label = 0xFFFF;
  };
  std::map<std::uint16_t, Instance> instances;
  std::map<std::pair<std::uint16_t, std::uint16_t>, std::uint32_t> contacts;  ///< (lower id, higher id) -> voxel pairs
};

inline bool onSurface(const SemanticVoxel& v, double band) { return v.instance != 0 && v.weight > 0 && std::abs(v.sdf) <= band; }

/// A block and its 26 neighbours, looked up once: voxel neighbours across a block face then
/// cost no hash lookup each.
template <typename BlockT>
class NeighbourBlocks {
 public:
  template <typename Map>
  NeighbourBlocks(Map& map, const BlockIndex& centre) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) blocks_[static_cast<std::size_t>(neighbourSlot(dx, dy, dz))] = map.find(centre + BlockIndex(dx, dy, dz));
  }
  BlockT* centre() const { return blocks_[kCentreSlot]; }
  /// The voxel at local coordinates (each in [-1, kEdge]) or nullptr when its block is absent.
  auto* at(int x, int y, int z) const {
    constexpr int n = SemanticMap::kBlockEdge;
    const int bx = x < 0 ? -1 : (x >= n ? 1 : 0), by = y < 0 ? -1 : (y >= n ? 1 : 0), bz = z < 0 ? -1 : (z >= n ? 1 : 0);
    BlockT* b = blocks_[static_cast<std::size_t>(neighbourSlot(bx, by, bz))];
    return b ? &b->at(x - bx * n, y - by * n, z - bz * n) : nullptr;
  }

 private:
  std::array<BlockT*, kNeighbourhoodSlots> blocks_{};
};

/// Counts over `blocks` (every block holding an instance voxel). Contacts are 26-neighbour
/// voxel pairs, each counted once, between surface voxels of one label and two instances.
inline InstanceSurfaceStats surfaceStats(const SemanticMap& map, const std::vector<BlockIndex>& blocks, double band) {
  InstanceSurfaceStats st;
  // The 13 forward offsets of the 26-neighbourhood: each unordered pair is visited once.
  std::vector<Eigen::Vector3i> forward;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int order = dz * 9 + dy * 3 + dx;
        if (order > 0) forward.emplace_back(dx, dy, dz);
      }
  constexpr int n = SemanticMap::kBlockEdge;
  std::vector<InstanceSurfaceStats::Instance> per_id(0x10000);  // flat: one entry per possible id
  for (const BlockIndex& bi : blocks) {
    const NeighbourBlocks<const SemanticMap::Block> nb(map, bi);
    const SemanticMap::Block* b = nb.centre();
    if (!b) continue;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const SemanticVoxel& v = b->at(x, y, z);
          if (!onSurface(v, band)) continue;
          auto& inst = per_id[v.instance];
          ++inst.voxels;
          inst.label = v.label;
          for (const Eigen::Vector3i& d : forward) {
            const SemanticVoxel* u = nb.at(x + d.x(), y + d.y(), z + d.z());
            if (!u || !onSurface(*u, band) || u->instance == v.instance || u->label != v.label) continue;
            ++st.contacts[{std::min(v.instance, u->instance), std::max(v.instance, u->instance)}];
          }
        }
  }
  for (std::size_t id = 1; id < per_id.size(); ++id)
    if (per_id[id].voxels) st.instances.emplace(static_cast<std::uint16_t>(id), per_id[id]);
  return st;
}

/// The folds the counts call for: (instance, instance it joins), the latter 0 when it is
/// dissolved. First the pairs that touch over `touch_voxels` and that `seen_apart` says the
/// masks never showed as two objects (one object first seen from two sides), most contact
/// first; then the fragments, smallest first. Sizes and contacts accumulate as instances
/// join, so a chain of small pieces ends in the object they all belong to.
template <typename SeenApart>
std::vector<std::pair<std::uint16_t, std::uint16_t>> planFolds(const InstanceSurfaceStats& st, const FragmentParams& p,
                                                               SeenApart&& seen_apart) {
  std::map<std::uint16_t, std::uint16_t> parent;
  std::map<std::uint16_t, std::uint32_t> size;
  std::map<std::uint16_t, std::map<std::uint16_t, std::uint32_t>> touching;
  for (const auto& [id, inst] : st.instances) {
    parent[id] = id;
    size[id] = inst.voxels;
  }
  for (const auto& [pair, count] : st.contacts) {
    touching[pair.first][pair.second] += count;
    touching[pair.second][pair.first] += count;
  }
  auto root = [&](std::uint16_t id) {
    while (parent.count(id) && parent[id] != id) id = parent[id];
    return id;
  };
  std::vector<std::pair<std::uint16_t, std::uint16_t>> folds;
  auto join = [&](std::uint16_t from, std::uint16_t to) {
    parent[from] = to;
    size[to] += size[from];
    for (const auto& [other, c] : touching[from])
      if (other != to) {
        touching[to][other] += c;
        touching[other][to] += c;
      }
    folds.emplace_back(from, to);
  };
  // One object seen as two instances: touching, never apart. Contacts by root, most first.
  std::vector<std::tuple<std::uint32_t, std::uint16_t, std::uint16_t>> pairs;
  for (const auto& [pair, count] : st.contacts)
    if (count >= static_cast<std::uint32_t>(p.touch_voxels)) pairs.emplace_back(count, pair.first, pair.second);
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) > std::get<0>(b) : std::tie(std::get<1>(a), std::get<2>(a)) < std::tie(std::get<1>(b), std::get<2>(b));
  });
  for (const auto& [count, a0, b0] : pairs) {
    const std::uint16_t a = root(a0), b = root(b0);
    if (a == b || a == 0 || b == 0 || seen_apart(a0, b0) || seen_apart(a, b)) continue;
    // The larger survives (ties: the older id), so that an object keeps its id.
    const bool a_survives = size[a] > size[b] || (size[a] == size[b] && a < b);
    join(a_survives ? b : a, a_survives ? a : b);
  }
  std::vector<std::pair<std::uint32_t, std::uint16_t>> order;  // (size, id): smallest first, ties by id
  for (const auto& [id, s] : size) order.emplace_back(s, id);
  std::sort(order.begin(), order.end());
  for (const auto& [unused, id] : order) {
    if (root(id) != id) continue;  // joined another in the first pass
    const std::uint32_t mine = size[id];
    // The neighbour it shares the most surface with, among instances at least as large.
    std::uint16_t best = 0;
    std::uint32_t best_contact = 0;
    std::map<std::uint16_t, std::uint32_t> merged;  // contacts by current root
    for (const auto& [other, c] : touching[id]) {
      const std::uint16_t r = root(other);
      if (r != id && r != 0) merged[r] += c;
    }
    for (const auto& [r, c] : merged) {
      const bool larger = size[r] > mine || (size[r] == mine && r < id);
      if (larger && (c > best_contact || (c == best_contact && r < best))) {
        best = r;
        best_contact = c;
      }
    }
    const bool fragment_of_best = best != 0 && (mine < static_cast<std::uint32_t>(p.fragment_voxels) || mine < p.fragment_share * size[best]);
    if (fragment_of_best) {
      join(id, best);
    } else if (best == 0 && merged.empty() && mine < static_cast<std::uint32_t>(p.min_voxels)) {
      parent[id] = 0;
      folds.emplace_back(id, 0);
    }
  }
  return folds;
}

/// Thing-class surface voxels without an instance (their segments were too small to get
/// one, or their instance was dissolved) join the instance of a touching surface voxel of
/// their class, the smallest id among those touching; `rounds` passes let them grow
/// inwards from an object's edge. Returns the blocks changed. `thing[label]`: the class
/// carries instances. Serial and in block order: the same map gives the same result.
inline std::vector<BlockIndex> adoptOrphans(SemanticMap& map, const std::vector<BlockIndex>& blocks, double band,
                                            const std::vector<std::uint8_t>& thing, int rounds) {
  auto surface = [&](const SemanticVoxel& v) { return v.weight > 0 && std::abs(v.sdf) <= band; };
  constexpr int n = SemanticMap::kBlockEdge;
  std::vector<BlockIndex> changed;
  std::vector<std::pair<SemanticVoxel*, std::uint16_t>> adopted;
  for (int round = 0; round < rounds; ++round) {
    adopted.clear();
    for (const BlockIndex& bi : blocks) {
      const NeighbourBlocks<SemanticMap::Block> nb(map, bi);
      SemanticMap::Block* b = nb.centre();
      if (!b) continue;
      bool here = false;
      for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x) {
            SemanticVoxel& v = b->at(x, y, z);
            if (v.instance != 0 || v.label >= thing.size() || !thing[v.label] || !surface(v)) continue;
            std::uint16_t best = 0;
            for (int dz = -1; dz <= 1; ++dz)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  const SemanticVoxel* u = nb.at(x + dx, y + dy, z + dz);
                  if (u && u->instance != 0 && u->label == v.label && surface(*u) && (best == 0 || u->instance < best)) best = u->instance;
                }
            if (best != 0) {
              adopted.emplace_back(&v, best);  // applied after the pass: a round grows by one voxel
              here = true;
            }
          }
      if (here) changed.push_back(bi);
    }
    if (adopted.empty()) break;
    for (const auto& [v, id] : adopted) v->instance = id;
  }
  sortUniqueBlocks(changed);
  return changed;
}

}  // namespace semesh::tsdf
