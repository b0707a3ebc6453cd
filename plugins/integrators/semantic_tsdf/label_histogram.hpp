#pragma once
// A voxel's top-K label histogram (eq. 2's accumulation) and the per-scan majority vote
// that feeds it.
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "semesh/point_types.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// Which label a voxel's histogram gives it. The argmax, except for thin classes (railings,
/// posts: the class table's thin: true): their masks are narrower than the masks' boundary
/// error, so the wall behind a post wins most views of it even where the post's own segment
/// is right. A thin class holding at least `thin_share` of the voxel's votes takes the voxel
/// (the largest such one); thin_share 0 (or no thin class) is the plain argmax.
struct LabelRule {
  std::vector<std::uint8_t> thin;  ///< by label id (empty: none)
  float thin_share = 0;

  bool isThin(std::uint16_t label) const { return label < thin.size() && thin[label]; }
  std::uint16_t labelOf(const SemanticVoxel& v) const {
    int top = 0;
    std::uint32_t sum = 0;
    for (int k = 0; k < kLabelSlots; ++k) {
      const auto c = v.hist_count[static_cast<std::size_t>(k)];
      sum += c;
      if (c > v.hist_count[static_cast<std::size_t>(top)]) top = k;
    }
    if (thin_share > 0 && !thin.empty()) {
      int best_thin = -1;
      for (int k = 0; k < kLabelSlots; ++k) {
        const auto c = v.hist_count[static_cast<std::size_t>(k)];
        if (c == 0 || !isThin(v.hist_label[static_cast<std::size_t>(k)]) || static_cast<float>(c) < thin_share * static_cast<float>(sum)) continue;
        if (best_thin < 0 || c > v.hist_count[static_cast<std::size_t>(best_thin)]) best_thin = k;
      }
      if (best_thin >= 0) top = best_thin;
    }
    return v.hist_label[static_cast<std::size_t>(top)];
  }
};

/// Adds `inc` (in confidence units) to `label`'s histogram slot and updates the voxel's
/// label to the one `rule` picks (without a rule: the argmax). A label not in the histogram takes the weakest slot
/// only if it outweighs it (top-K). Counts are fixed point; on overflow all are halved.
inline void addToHistogram(SemanticVoxel& v, std::uint16_t label, float inc, const LabelRule& rule = LabelRule{}) {
  // One vote is at most a full slot (an increment beyond 64 confidence units, or NaN,
  // cannot be stored and would never fit by halving the others).
  if (!(inc > 0)) return;
  const auto units = static_cast<std::uint32_t>(std::lround(std::min(inc, 0xFFFF / SemanticVoxel::kHistScale) * SemanticVoxel::kHistScale));
  if (units == 0) return;
  int slot = -1, weakest = 0;
  for (int k = 0; k < kLabelSlots; ++k) {
    if (v.hist_label[static_cast<std::size_t>(k)] == label) slot = k;
    if (v.hist_count[static_cast<std::size_t>(k)] < v.hist_count[static_cast<std::size_t>(weakest)]) weakest = k;
  }
  if (slot < 0) {
    if (v.hist_label[static_cast<std::size_t>(weakest)] != kNoLabel && v.hist_count[static_cast<std::size_t>(weakest)] >= units) return;
    slot = weakest;
    v.hist_label[static_cast<std::size_t>(slot)] = label;
    v.hist_count[static_cast<std::size_t>(slot)] = 0;
  }
  auto& c = v.hist_count[static_cast<std::size_t>(slot)];
  while (c > 0 && static_cast<std::uint32_t>(c) + units > 0xFFFF)  // halve all: the ratios stay
    for (auto& h : v.hist_count) h = static_cast<std::uint16_t>(h / 2);
  c = static_cast<std::uint16_t>(std::min<std::uint32_t>(0xFFFF, static_cast<std::uint32_t>(c) + units));
  // Unlabelled points never vote, so a label is never overwritten by "no label".
  v.label = rule.labelOf(v);
}

/// The labelled points of one voxel in one scan. The winner is the label with most
/// points (ties: the smaller id); it brings its mean range and mean mask score, and the
/// map instance most of its points were assigned to (ties: the smaller id, 0 = none).
/// Fixed capacity (no allocation in the integrator's inner loop): beyond kLabels distinct
/// labels or kInstances instances per label in one voxel and scan, further ones are not
/// counted (dropped() says how many points that affected).
class VoxelVote {
 public:
  static constexpr int kLabels = 8, kInstances = 4;
  void clear() {
    used_ = 0;
    dropped_ = 0;
  }
  void add(std::uint16_t label, float range, float score, std::uint16_t instance) {
    int i = 0;
    while (i < used_ && entries_[i].label != label) ++i;
    if (i == used_) {
      if (used_ == kLabels) {
        ++dropped_;
        return;
      }
      entries_[used_++] = Entry{label};
    }
    entries_[i].add(range, score, instance);
  }
  bool empty() const { return used_ == 0; }
  int dropped() const { return dropped_; }

  struct Result {
    std::uint16_t label = kNoLabel;
    int votes = 0;
    double mean_range = 0, mean_score = 0;
    std::uint16_t instance = 0;
  };
  Result winner() const {
    const Entry* best = nullptr;
    for (int i = 0; i < used_; ++i) {
      const Entry& e = entries_[i];
      if (!best || e.n > best->n || (e.n == best->n && e.label < best->label)) best = &e;
    }
    Result r;
    if (!best) return r;
    r.label = best->label;
    r.votes = best->n;
    r.mean_range = best->range_sum / best->n;
    r.mean_score = best->score_sum / best->n;
    int best_count = 0;
    for (int k = 0; k < best->used; ++k) {
      const std::uint16_t inst = best->instances[k];
      const int n = best->counts[k];
      if (inst != 0 && (n > best_count || (n == best_count && inst < r.instance))) {
        r.instance = inst;
        best_count = n;
      }
    }
    return r;
  }

 private:
  struct Entry {
    std::uint16_t label = 0;
    int n = 0;
    double range_sum = 0, score_sum = 0;
    int used = 0;
    std::array<std::uint16_t, kInstances> instances{};
    std::array<int, kInstances> counts{};
    void add(float range, float score, std::uint16_t instance) {
      ++n;
      range_sum += range;
      score_sum += score;
      for (int k = 0; k < used; ++k)
        if (instances[k] == instance) {
          ++counts[k];
          return;
        }
      if (used < kInstances) {
        instances[used] = instance;
        counts[used++] = 1;
      }
    }
  };
  std::array<Entry, kLabels> entries_{};
  int used_ = 0, dropped_ = 0;
};

}  // namespace semesh::tsdf
