#pragma once
// The map's instance layer, beside the TSDF: which mask segment of a frame is which map
// instance (InstanceTracker), which blocks hold each instance (InstanceBlockIndex), and
// the rewrites that merging and fragment folding make in those blocks.
//
// Thing classes only: a stuff class (wall, floor, ceiling, the class table's thing: false)
// is one segment per class in panoptic terms, and a per-segment instance on it only
// striped walls with dozens of ids that no user asked for.
#include <algorithm>
#include <cstdint>
#include <tuple>
#include <utility>
#include <unordered_map>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "fragment_folding.hpp"
#include "instance_blocks.hpp"
#include "instance_tracker.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

class MapInstances {
 public:
  MapInstances() = default;
  /// `instanced[label]`: the class carries instances (thing classes).
  MapInstances(const InstanceParams& tracking, const FragmentParams& folding, double band, std::vector<std::uint8_t> instanced)
      : tracker_(tracking), folding_(folding), band_(band), instanced_(std::move(instanced)) {}

  InstanceBlockIndex& blocks() { return blocks_; }

  /// A loaded map: its instance ids are taken, and the instance -> blocks index is rebuilt
  /// so that merges still find every voxel.
  void mapLoaded(const SemanticMap& map) {
    std::uint16_t max_id = 0;
    for (const BlockIndex& b : map.blockIndices()) max_id = std::max(max_id, blocks_.noteBlock(*map.find(b)));
    tracker_.reserveIds(max_id);
  }

  /// This frame's segments matched to map instances. Per point: its segment key (class << 32
  /// | mask instance, 0: none), the map instance seen at its hit voxel (0: none); out: the
  /// point's segment + 1 (0: none) and the instance of each segment.
  const std::vector<std::uint16_t>& assign(const std::vector<std::uint64_t>& segment_key, const std::vector<std::uint16_t>& seen,
                                           std::vector<std::uint32_t>& segment_of) {
    segment_ids_.clear();
    segments_.clear();
    std::uint64_t last_key = 0;
    std::uint32_t last_seg = 0;
    for (std::size_t i = 0; i < segment_key.size(); ++i) {
      const std::uint64_t key = segment_key[i];
      if (key == 0) continue;  // invalid, unlabelled, stuff or no mask instance
      if (key != last_key) {
        auto [it, fresh] = segment_ids_.try_emplace(key, static_cast<std::uint32_t>(segments_.size()));
        if (fresh) {
          segments_.emplace_back();
          segments_.back().label = static_cast<std::uint16_t>(key >> 32);
          segments_.back().frame = static_cast<std::uint16_t>(key >> 16);  // the instance's bits 16-31
        }
        last_key = key;
        last_seg = it->second;
      }
      segment_of[i] = last_seg + 1;
      SegmentObservation& s = segments_[last_seg];
      ++s.points;
      if (const std::uint16_t id = seen[i]; id != 0) {
        auto& ov = s.overlaps;
        auto it = std::find_if(ov.begin(), ov.end(), [&](const auto& e) { return e.first == id; });
        if (it == ov.end()) ov.emplace_back(id, 1);
        else ++it->second;
      }
    }
    assigned_ = tracker_.assign(segments_);
    return assigned_;
  }

  /// After a scan's integration: the tracker's merges applied, and every `every_scans`
  /// scans the fragments folded.
  void afterScan(SemanticMap& map, BlockIndexSet& changed, RunReport* report) {
    applyMerges(map, changed, report);
    if (folding_.enabled && ++scans_since_folding_ >= folding_.every_scans) foldFragments(map, changed, report);
  }

  /// After the last scan: the fragments still standing folded.
  void flush(SemanticMap& map, BlockIndexSet& changed, RunReport* report) {
    applyMerges(map, changed, report);
    if (folding_.enabled) foldFragments(map, changed, report);
  }

  const InstanceTracker& tracker() const { return tracker_; }

 private:
  void foldFragments(SemanticMap& map, BlockIndexSet& changed, RunReport* report) {
    scans_since_folding_ = 0;
    const std::vector<BlockIndex> where = blocks_.allBlocks();
    const std::size_t before = tracker_.foldCount();
    for (const auto& [from, to] : planFolds(surfaceStats(map, where, band_), folding_,
                                                 [&](std::uint16_t a, std::uint16_t b) { return tracker_.seenApart(a, b); })) tracker_.fold(from, to);
    applyMerges(map, changed, nullptr);
    if (report) report->count("integrator.instance_folds", static_cast<std::int64_t>(tracker_.foldCount() - before));
    // Orphans may lie in a block next to the object's, one no instance voxel was noted in.
    std::vector<BlockIndex> around;
    for (const BlockIndex& b : where)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (map.find(b + BlockIndex(dx, dy, dz))) around.push_back(b + BlockIndex(dx, dy, dz));
    sortUniqueBlocks(around);
    for (const BlockIndex& bi : adoptOrphans(map, around, band_, instanced_, folding_.orphan_rounds)) {
      changed.insert(bi);
      blocks_.noteBlock(*map.find(bi));
    }
  }

  /// Voxels of a merged (or dissolved) instance take the survivor's id (0) in place, in
  /// the blocks the index names (not the whole map); in parallel over those blocks.
  void applyMerges(SemanticMap& map, BlockIndexSet& changed, RunReport* report) {
    const auto merges = tracker_.takeMerges();
    if (merges.empty()) return;
    if (report) report->count("integrator.instance_merges", static_cast<std::int64_t>(merges.size()));
    for (const auto& [from, to] : merges) {
      const std::vector<BlockIndex> where = blocks_.take(from);
      const std::uint16_t survivor = tracker_.resolve(to);
      std::vector<std::uint8_t> touched(where.size(), 0);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, where.size(), 4), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
          SemanticMap::Block* b = map.find(where[k]);
          if (!b) continue;
          for (SemanticVoxel& v : b->voxels)
            if (v.instance == from) {
              v.instance = survivor;
              touched[k] = 1;
            }
        }
      });
      for (std::size_t k = 0; k < where.size(); ++k)
        if (touched[k]) {
          changed.insert(where[k]);
          if (survivor != 0) blocks_.note(survivor, where[k]);
        }
    }
  }

  InstanceTracker tracker_;
  FragmentParams folding_;
  double band_ = 0.1;
  std::vector<std::uint8_t> instanced_;
  int scans_since_folding_ = 0;
  InstanceBlockIndex blocks_;
  std::unordered_map<std::uint64_t, std::uint32_t> segment_ids_;
  std::vector<SegmentObservation> segments_;
  std::vector<std::uint16_t> assigned_;
};

}  // namespace semesh::tsdf
