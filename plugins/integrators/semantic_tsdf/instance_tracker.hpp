#pragma once
// Map instances from per-frame mask segments: a greedy one-to-one assignment of this
// frame's segments to the map instances they overlap, and a temporal consolidation that
// merges two map instances once segments have kept covering both of them whole.
//
// Pure bookkeeping with no map access, so that assignment and merging can be checked on
// constructed sequences; the integrator collects the overlaps and rewrites voxels.
#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

namespace semesh::tsdf {

struct InstanceParams {
  bool assign = true;            ///< off: no map instances at all (voxel instance stays 0)
  bool consolidate = true;       ///< off: instances are never merged
  double min_overlap = 0.2;      ///< share of a segment's points that must hit an instance
  int min_segment_points = 10;   ///< smaller unmatched segments get no new instance
  int merge_after = 3;           ///< frames in which one segment covered both instances
  /// Co-occurrence needs the segment to hold this share of the other instance's hits in the
  /// frame: a mask that bleeds a few pixels onto a neighbouring object of its class covers a
  /// rim of it, while one object seen as two instances lies inside the segment whole.
  double merge_containment = 0.5;
};

/// One mask segment of the current frame: its class, its points, and how many of those
/// hit voxels already carrying each (same-class) map instance near the surface.
struct SegmentObservation {
  std::uint16_t label = 0;
  std::uint32_t points = 0;
  std::vector<std::pair<std::uint16_t, std::uint32_t>> overlaps;  ///< (map instance, points)
  std::uint16_t frame = 0;  ///< the camera frame of the scan it came from
};

class InstanceTracker {
 public:
  static constexpr std::uint16_t kNone = 0;
  static constexpr std::uint32_t kMaxInstance = 0xFFFF;

  explicit InstanceTracker(InstanceParams p = {}) : p_(p), parent_(1, 0) {}

  /// The map instance of each segment (kNone when it gets none). Greedy: the (segment,
  /// instance) pairs with the largest overlap are matched first, each segment once and each
  /// instance at most once per camera frame (the scan's frames each see the object once, so
  /// its segments in two frames share the instance); unmatched segments start new
  /// instances (a new object's segments in two frames start two, which co-occurrence or
  /// touching surfaces join later).
  std::vector<std::uint16_t> assign(const std::vector<SegmentObservation>& segments) {
    std::vector<std::uint16_t> out(segments.size(), kNone);
    if (!p_.assign) return out;
    struct Pair {
      std::uint32_t count;
      std::size_t segment;
      std::uint16_t instance;
    };
    std::vector<Pair> pairs;
    std::vector<std::vector<std::pair<std::uint16_t, std::uint32_t>>> resolved(segments.size());
    for (std::size_t s = 0; s < segments.size(); ++s) {
      // Overlaps are given by stored id; merged ids count toward their survivor.
      std::map<std::uint16_t, std::uint32_t> by_instance;
      for (const auto& [inst, n] : segments[s].overlaps)
        if (inst != kNone && resolve(inst) != kNone) by_instance[resolve(inst)] += n;
      for (const auto& [inst, n] : by_instance) {
        resolved[s].emplace_back(inst, n);
        if (n >= p_.min_overlap * segments[s].points) pairs.push_back({n, s, inst});
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      return std::make_tuple(b.count, a.segment, a.instance) < std::make_tuple(a.count, b.segment, b.instance);
    });
    std::set<std::pair<std::uint16_t, std::uint16_t>> taken;  // (frame, instance)
    for (const Pair& pr : pairs) {
      if (out[pr.segment] != kNone || !taken.insert({segments[pr.segment].frame, pr.instance}).second) continue;
      out[pr.segment] = pr.instance;
    }
    for (std::size_t s = 0; s < segments.size(); ++s) {
      if (out[s] != kNone) continue;
      if (segments[s].points < static_cast<std::uint32_t>(p_.min_segment_points)) continue;
      out[s] = newInstance();
      if (out[s] == kNone) ++exhausted_;
    }
    recordSeenApart(segments, out);
    if (p_.consolidate) recordCooccurrence(segments, resolved, out);
    return out;
  }

  /// Whether two instances (any ids; their survivors are compared) were ever matched to
  /// two different segments of one frame: the model then saw two objects, and neither
  /// co-occurrence nor touching surfaces merge them.
  bool seenApart(std::uint16_t a, std::uint16_t b) const {
    a = resolve(a);
    b = resolve(b);
    return a != b && apart_.count({std::min(a, b), std::max(a, b)}) > 0;
  }

  /// The surviving id of an instance (itself unless it was merged into another).
  std::uint16_t resolve(std::uint16_t id) const {
    while (id < parent_.size() && parent_[id] != id) id = parent_[id];
    return id;
  }

  /// Ids up to `max_id` are taken (by a loaded map): new instances start above them.
  void reserveIds(std::uint16_t max_id) {
    while (parent_.size() <= max_id) parent_.push_back(static_cast<std::uint16_t>(parent_.size()));
  }
  /// Merges decided since the last call: (merged id, surviving id; kNone: dissolved).
  std::vector<std::pair<std::uint16_t, std::uint16_t>> takeMerges() { return std::exchange(merges_, {}); }

  /// A merge decided outside the tracker (the spatial fragment folding): `from` joins `to`,
  /// or is dissolved with `to` = kNone; segments that later hit `from` count for `to`.
  void fold(std::uint16_t from, std::uint16_t to) {
    from = resolve(from);
    to = resolve(to);
    if (from == kNone || from == to || from >= parent_.size()) return;
    parent_[from] = to;
    rekeyApart(from, to);
    merges_.emplace_back(from, to);
    ++fold_count_;
  }

  std::size_t instanceCount() const { return parent_.size() - 1; }
  std::size_t exhausted() const { return exhausted_; }
  std::size_t mergeCount() const { return merge_count_; }
  std::size_t foldCount() const { return fold_count_; }

 private:
  std::uint16_t newInstance() {
    if (parent_.size() > kMaxInstance) return kNone;
    const auto id = static_cast<std::uint16_t>(parent_.size());
    parent_.push_back(id);
    return id;
  }

  /// A segment matched to a that also covers b (enough of its points, and most of b's hits
  /// in this frame) is evidence that a and b are one object; after merge_after such frames,
  /// the younger id joins the older.
  void recordCooccurrence(const std::vector<SegmentObservation>& segments,
                          const std::vector<std::vector<std::pair<std::uint16_t, std::uint32_t>>>& resolved,
                          const std::vector<std::uint16_t>& assigned) {
    std::map<std::uint16_t, std::uint32_t> hits;  // per instance, over every segment of the frame
    for (const auto& overlaps : resolved)
      for (const auto& [inst, n] : overlaps) hits[inst] += n;
    for (std::size_t s = 0; s < segments.size(); ++s) {
      const std::uint16_t a = assigned[s];
      if (a == kNone) continue;
      for (const auto& [b, n] : resolved[s]) {
        if (b == a || n < p_.min_overlap * segments[s].points || n < p_.merge_containment * hits[b]) continue;
        const std::uint16_t ra = resolve(a), rb = resolve(b);
        const std::pair<std::uint16_t, std::uint16_t> key{std::min(ra, rb), std::max(ra, rb)};
        if (key.first == key.second) continue;
        if (apart_.count(key)) continue;
        if (++cooccurrence_[key] < p_.merge_after) continue;
        parent_[key.second] = key.first;
        rekeyApart(key.second, key.first);
        merges_.emplace_back(key.second, key.first);
        ++merge_count_;
        cooccurrence_.erase(key);
      }
    }
  }

  /// Every pair of instances matched to different segments of one class in one camera frame.
  void recordSeenApart(const std::vector<SegmentObservation>& segments, const std::vector<std::uint16_t>& assigned) {
    for (std::size_t s = 0; s < segments.size(); ++s)
      for (std::size_t t = s + 1; t < segments.size(); ++t) {
        const std::uint16_t a = assigned[s], b = assigned[t];
        if (a == kNone || b == kNone || a == b || segments[s].label != segments[t].label || segments[s].frame != segments[t].frame) continue;
        apart_.insert({std::min(a, b), std::max(a, b)});
      }
  }
  /// `from` joined `to`: what was seen apart from `from` is apart from `to` (kNone: forgotten).
  void rekeyApart(std::uint16_t from, std::uint16_t to) {
    std::vector<std::pair<std::uint16_t, std::uint16_t>> moved;
    for (auto it = apart_.begin(); it != apart_.end();) {
      if (it->first == from || it->second == from) {
        const std::uint16_t other = it->first == from ? it->second : it->first;
        if (to != kNone && other != to) moved.emplace_back(std::min(other, to), std::max(other, to));
        it = apart_.erase(it);
      } else {
        ++it;
      }
    }
    apart_.insert(moved.begin(), moved.end());
  }

  InstanceParams p_;
  std::set<std::pair<std::uint16_t, std::uint16_t>> apart_;
  std::vector<std::uint16_t> parent_;  ///< union-find over instance ids; 0 is "none"
  std::map<std::pair<std::uint16_t, std::uint16_t>, int> cooccurrence_;
  std::vector<std::pair<std::uint16_t, std::uint16_t>> merges_;
  std::size_t exhausted_ = 0, merge_count_ = 0, fold_count_ = 0;
};

}  // namespace semesh::tsdf
