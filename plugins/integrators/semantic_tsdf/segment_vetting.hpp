#pragma once
// Segment vetting: a mask segment whose class the map has already settled otherwise for
// most of its surface gives no label votes this scan.
//
// Why: a segmentation model gets an occasional segment's class wrong as a whole (a wall
// seen as a door, the floor as the ceiling), with every pixel of it. Per voxel, the
// majority vote outvotes such a frame wherever other frames saw the same surface, but the
// parts only that frame labelled (a frame's edge, far surface, the barely seen ceiling)
// keep the wrong class, and a few hundred such faces are a false object or a false stuff
// class in the mesh. The segment is the unit the model erred on, so it is judged whole:
// where most of its points land on voxels the map has settled as another class, none of
// its points vote, including those on surface nobody labelled yet.
//
// Only settled voxels count (their label holds `evidence` full-score votes at the point's
// range), so that a wrong frame labelling new surface first does not lock its error in:
// the frames after it still vote there until their class is settled.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "semesh/point_types.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

struct VettingParams {
  bool enabled = true;
  double evidence = 3.0;      ///< a voxel's label is settled at this many full-score votes at the point's range
  double disagreement = 0.6;  ///< share of a segment's checked points on settled voxels of another class
  int min_points = 20;        ///< fewer checked points: the segment is not judged
};

/// What a settled voxel says of one labelled point.
enum class MapOpinion : std::uint8_t { None = 0, Agrees = 1, Disagrees = 2 };

/// `vote` is one full-score vote at the point's range (eq. 2's increment).
inline MapOpinion mapOpinion(const SemanticVoxel& v, std::uint16_t label, double vote, const VettingParams& p) {
  if (v.label == kNoLabel || label == kNoLabel) return MapOpinion::None;
  if (v.label == label) return MapOpinion::Agrees;
  double settled = 0;
  for (int k = 0; k < kLabelSlots; ++k)
    if (v.hist_label[static_cast<std::size_t>(k)] == v.label) settled = v.count(k);
  return settled >= p.evidence * vote ? MapOpinion::Disagrees : MapOpinion::None;
}

class SegmentVetting {
 public:
  SegmentVetting() = default;
  explicit SegmentVetting(VettingParams p) : p_(p) {}
  bool enabled() const { return p_.enabled; }
  const VettingParams& params() const { return p_; }

  /// Per point: its segment (class << 32 | mask instance; 0: none) and the map's opinion.
  /// Returns, per point, whether its segment is vetoed; the counts of vetoed segments and
  /// points are in vetoedSegments() / vetoedPoints(). Serial and in point order.
  const std::vector<std::uint8_t>& vet(const std::vector<std::uint64_t>& segment, const std::vector<MapOpinion>& opinion) {
    tallies_.clear();
    for (std::size_t i = 0; i < segment.size(); ++i) {
      if (segment[i] == 0 || opinion[i] == MapOpinion::None) continue;
      Tally& t = tallies_[segment[i]];  // a few dozen segments a scan
      ++t.checked;
      if (opinion[i] == MapOpinion::Disagrees) ++t.disagree;
    }
    vetoed_segments_ = 0;
    for (auto& [key, t] : tallies_) {
      t.vetoed = t.checked >= static_cast<std::uint32_t>(p_.min_points) && t.disagree >= p_.disagreement * t.checked;
      vetoed_segments_ += t.vetoed;
    }
    vetoed_.assign(segment.size(), 0);
    vetoed_points_ = 0;
    if (vetoed_segments_ == 0) return vetoed_;
    std::uint64_t last = 0;
    bool last_vetoed = false;
    for (std::size_t i = 0; i < segment.size(); ++i) {
      if (segment[i] == 0) continue;
      if (segment[i] != last) {
        const auto it = tallies_.find(segment[i]);
        last = segment[i];
        last_vetoed = it != tallies_.end() && it->second.vetoed;
      }
      if (last_vetoed) {
        vetoed_[i] = 1;
        ++vetoed_points_;
      }
    }
    return vetoed_;
  }
  std::int64_t vetoedSegments() const { return vetoed_segments_; }
  std::int64_t vetoedPoints() const { return vetoed_points_; }

 private:
  struct Tally {
    std::uint32_t checked = 0, disagree = 0;
    bool vetoed = false;
  };
  VettingParams p_;
  std::unordered_map<std::uint64_t, Tally> tallies_;
  std::vector<std::uint8_t> vetoed_;
  std::int64_t vetoed_segments_ = 0, vetoed_points_ = 0;
};

}  // namespace semesh::tsdf
