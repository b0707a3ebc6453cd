// Mesher `marching_cubes`: incremental marching cubes on the TSDF's zero level set, with
// a class and a map instance on every vertex and triangle.
//
// update() re-meshes only the blocks whose voxels changed by more than a tolerance since
// they were last meshed (a LiDAR scan indoors touches most of the map, mostly by
// millimetres), with their -x/-y/-z neighbours (whose border cells read them), in
// parallel; smaller changes wait and are meshed at the end of the run (finish()), so the
// exported mesh is exactly the map's. mesh() welds the per-block pieces when it is asked
// for (a run that only exports at the end welds once).
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <tuple>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "block_mesher.hpp"
#include "level_mesher.hpp"
#include "mesh_assembly.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::mc;


bool blockLess(const BlockIndex& a, const BlockIndex& b) { return std::tie(a.z(), a.y(), a.x()) < std::tie(b.z(), b.y(), b.x()); }

class MarchingCubes : public Mesher {
 public:
  explicit MarchingCubes(const StageInit& init) : colours_(makeColourTable(init.classes)) {
    const ParamSet& p = init.params;
    params_.min_weight = static_cast<float>(p.getDouble("min_weight"));
    min_component_ = static_cast<std::size_t>(p.getInt("min_component_triangles"));
    tolerance_ = static_cast<float>(p.getDouble("remesh_tolerance_voxels"));
    update_every_ = static_cast<int>(p.getInt("update_every"));
    score_tolerance_ = static_cast<int>(p.getDouble("remesh_score_tolerance") * SemanticVoxel::kScoreScale);
    decimate_ = p.getDouble("decimate");
    decimate_error_ = p.getDouble("decimate_error");
    const auto threads = p.getInt("threads");
    arena_ = std::make_unique<tbb::task_arena>(threads > 0 ? static_cast<int>(threads) : tbb::task_arena::automatic);
  }

  void update(const SemanticMap& map, const BlockIndexSet& changed) override {
    map_ = &map;
    // Candidates: blocks changed now, and blocks changed earlier by less than the
    // tolerance (still waiting). Each is compared with the voxels it was last meshed from.
    last_remeshed_.clear();
    for (const BlockIndex& b : changed) stale_.insert(b);
    if (++scans_since_update_ < update_every_) return;  // changes accumulate until then
    scans_since_update_ = 0;
    std::vector<BlockIndex> candidates(stale_.begin(), stale_.end());
    std::sort(candidates.begin(), candidates.end(), blockLess);
    if (!(tolerance_ > 0)) {  // no tolerance: every change is meshed, nothing to compare
      remesh(map, candidates);
      return;
    }
    std::vector<char> exceeded(candidates.size(), 0);
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 16), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) exceeded[i] = movedBeyondTolerance(map, candidates[i]);
      });
    });
    std::vector<BlockIndex> dirty;
    for (std::size_t i = 0; i < candidates.size(); ++i)
      if (exceeded[i]) dirty.push_back(candidates[i]);
    if (report_) report_->count("mesher.blocks_within_tolerance", static_cast<std::int64_t>(candidates.size() - dirty.size()));
    remesh(map, dirty);
  }

  /// The last scan's changes within the tolerance are meshed exactly before export.
  void finish() override {
    last_remeshed_.clear();
    if (!map_ || stale_.empty()) return;
    std::vector<BlockIndex> all(stale_.begin(), stale_.end());
    std::sort(all.begin(), all.end(), blockLess);
    remesh(*map_, all);
  }

  const SemanticMesh& mesh() const override {
    if (!dirty_) return mesh_;
    std::vector<const BlockMesh*> order;
    std::vector<BlockIndex> keys;
    keys.reserve(meshes_.size());
    for (const auto& kv : meshes_) keys.push_back(kv.first);
    std::sort(keys.begin(), keys.end(), blockLess);  // the same map gives the same mesh
    for (const BlockIndex& k : keys) order.push_back(&meshes_.at(k));
    assemble(order, mesh_);
    std::size_t dropped = dropSmallComponents(mesh_, min_component_);
    std::size_t decimated = decimateByPart(mesh_, decimate_, decimate_error_);
    computeVertexNormals(mesh_);
    if (report_) {
      report_->set("mesher.triangles_in_small_components", dropped);
      report_->set("mesher.triangles_decimated", decimated);
    }
    dirty_ = false;
    return mesh_;
  }

 private:
  /// What a block's mesh was made from: per voxel the signed distance, label, instance and
  /// scores, and whether it was observed (weight >= min_weight).
  struct Snapshot {
    std::array<float, SemanticMap::Block::kVoxels> sdf;
    std::array<std::uint16_t, SemanticMap::Block::kVoxels> label, instance, s_sem, s_geom;
    std::array<std::uint64_t, SemanticMap::Block::kVoxels / 64> observed;
  };

  bool movedBeyondTolerance(const SemanticMap& map, const BlockIndex& index) const {
    const SemanticMap::Block* b = map.find(index);
    auto it = snapshots_.find(index);
    if (!b || it == snapshots_.end()) return true;
    if (nearFineLevel(map, index)) return true;  // the snapshot holds the coarse level only
    const Snapshot& s = *it->second;
    // Only voxels near the surface can be corners of cells the surface crosses (a cell's
    // corners lie within sqrt(3) voxels of each other): changes farther out do not move
    // the mesh.
    const float near = 2.0f * static_cast<float>(map.voxelSize());
    const float tolerance = tolerance_ * static_cast<float>(map.voxelSize());
    for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
      const SemanticVoxel& v = b->voxels[static_cast<std::size_t>(i)];
      const auto k = static_cast<std::size_t>(i);
      const bool observed = v.weight >= params_.min_weight;
      const bool was_observed = (s.observed[k / 64] >> (k % 64)) & 1u;
      const bool relevant = (observed && std::abs(v.sdf) <= near) || (was_observed && std::abs(s.sdf[k]) <= near);
      if (!relevant) continue;
      if (observed != was_observed) return true;
      if (std::abs(v.sdf - s.sdf[k]) > tolerance || (tolerance == 0 && (v.sdf >= 0) != (s.sdf[k] >= 0)) || v.label != s.label[k] ||
          v.instance != s.instance[k] || std::abs(int(v.s_sem) - int(s.s_sem[k])) > score_tolerance_ ||
          std::abs(int(v.s_geom) - int(s.s_geom[k])) > score_tolerance_)
        return true;
    }
    return false;
  }

  void takeSnapshot(const SemanticMap::Block& b, Snapshot& s) const {
    s.observed.fill(0);
    for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
      const SemanticVoxel& v = b.voxels[static_cast<std::size_t>(i)];
      const auto k = static_cast<std::size_t>(i);
      s.sdf[k] = v.sdf;
      s.label[k] = v.label;
      s.instance[k] = v.instance;
      s.s_sem[k] = v.s_sem;
      s.s_geom[k] = v.s_geom;
      if (v.weight >= params_.min_weight) s.observed[k / 64] |= 1ull << (k % 64);
    }
  }

  /// Meshes `dirty` blocks and the blocks whose border cells read them (-x/-y/-z; all 26
  /// neighbours of a block with fine-level blocks, whose refined cells decide how the
  /// neighbours' cells meet them), and records what each was meshed from.
  void remesh(const SemanticMap& map, const std::vector<BlockIndex>& dirty) {
    std::vector<BlockIndex> to_mesh;
    to_mesh.reserve(dirty.size() * 3);
    BlockIndexSet seen;
    for (const BlockIndex& b : dirty) {
      if (hasFineBlocks(map, b)) {
        for (int d = 0; d < 27; ++d) {
          const BlockIndex n = b + BlockIndex(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);
          if (seen.insert(n).second) to_mesh.push_back(n);
        }
        continue;
      }
      for (int d = 0; d < 8; ++d) {
        const BlockIndex n = b - BlockIndex(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        if (seen.insert(n).second) to_mesh.push_back(n);
      }
    }
    std::sort(to_mesh.begin(), to_mesh.end(), blockLess);
    std::vector<BlockMesh*> slots(to_mesh.size(), nullptr);
    std::vector<Snapshot*> snaps(to_mesh.size(), nullptr);
    std::vector<const SemanticMap::Block*> blocks(to_mesh.size(), nullptr);
    for (std::size_t i = 0; i < to_mesh.size(); ++i) {
      blocks[i] = map.find(to_mesh[i]);
      stale_.erase(to_mesh[i]);
      if (blocks[i]) {
        slots[i] = &meshes_[to_mesh[i]];
        if (tolerance_ > 0) {
          auto& snap = snapshots_[to_mesh[i]];
          if (!snap) snap = std::make_unique<Snapshot>();
          snaps[i] = snap.get();
        }
      } else {
        meshes_.erase(to_mesh[i]);
        snapshots_.erase(to_mesh[i]);
      }
    }
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, to_mesh.size(), 4), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i)
          if (slots[i]) {
            if (nearFineLevel(map, to_mesh[i])) meshBlockAcrossLevels(map, to_mesh[i], colours_, params_, *slots[i]);
            else meshBlock(map, to_mesh[i], colours_, params_, *slots[i]);
            if (snaps[i]) takeSnapshot(*blocks[i], *snaps[i]);
          }
      });
    });
    for (std::size_t i = 0; i < to_mesh.size(); ++i)
      if (slots[i] && slots[i]->triangles.empty()) meshes_.erase(to_mesh[i]);
    if (report_) report_->count("mesher.blocks_meshed", static_cast<std::int64_t>(to_mesh.size()));
    if (!to_mesh.empty()) dirty_ = true;
    last_remeshed_.insert(last_remeshed_.end(), to_mesh.begin(), to_mesh.end());
  }

 public:
  const std::vector<BlockIndex>& lastRemeshed() const override { return last_remeshed_; }

  bool blockMesh(const BlockIndex& block, SemanticMesh& out) const override {
    out.clear();
    auto it = meshes_.find(block);
    if (it == meshes_.end() || it->second.triangles.empty()) return false;
    const BlockMesh& m = it->second;
    out.vertices.assign(m.vertices.begin(), m.vertices.end());
    out.faces.assign(m.triangles.begin(), m.triangles.end());
    out.face_label.assign(m.triangle_label.begin(), m.triangle_label.end());
    out.face_instance.assign(m.triangle_instance.begin(), m.triangle_instance.end());
    return true;
  }

 private:

  const SemanticMap* map_ = nullptr;
  int update_every_ = 1, scans_since_update_ = 0;
  BlockIndexSet stale_;
  std::unordered_map<BlockIndex, std::unique_ptr<Snapshot>, BlockIndexHash> snapshots_;
  float tolerance_ = 0;
  int score_tolerance_ = 0;
  const ColourTable colours_;
  MesherParams params_;
  std::size_t min_component_ = 0;
  double decimate_ = 1.0, decimate_error_ = 0.01;
  std::unique_ptr<tbb::task_arena> arena_;
  std::unordered_map<BlockIndex, BlockMesh, BlockIndexHash> meshes_;
  std::vector<BlockIndex> last_remeshed_;
  mutable SemanticMesh mesh_;
  mutable bool dirty_ = false;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("min_weight", 1e-3, "cells with a corner voxel below this weight are not meshed (unobserved)").range(0, 1e9),
          ParamSpec::real("remesh_tolerance_voxels", 0.0,
                          "a changed block is meshed again once a voxel near the surface moved more than this since it was last "
                          "meshed, or changed observation, class or instance (in voxels; 0: every change); the end of a run "
                          "meshes every change").range(0, 100),
          ParamSpec::integer("update_every", 10, "mesh every N scans (10: 1 Hz for a 10 Hz LiDAR, as Voxblox publishes) (changes accumulate; the end of a run meshes them all)").range(1, 100000),
          ParamSpec::real("remesh_score_tolerance", 0.05, "with remesh_tolerance_voxels > 0: the same for the uncertainty scores").range(0, 1),
          ParamSpec::integer("min_component_triangles", 0, "drop connected components with fewer triangles (0: keep all)").range(0, 100000000),
          ParamSpec::real("decimate", 1.0, "keep about this share of each class/instance part's triangles (meshoptimizer; 1: off)").range(0.01, 1.0),
          ParamSpec::real("decimate_error", 0.01, "meshoptimizer's error bound, relative to the mesh extent").range(1e-6, 1.0),
          ParamSpec::integer("threads", 0, "worker threads (0: all cores)").range(0, 1024)};
}

}  // namespace

SEMESH_PLUGIN(MarchingCubes, "marching_cubes", semesh::StageKind::Mesher,
              "incremental marching cubes with welded block borders, per-triangle class and instance", schema)
