// ProjectionFilter `depth_discontinuity`: a z-buffer of the projected points on a grid of
// `cell` pixels; a point deeper than the nearest point around its pixel by more than
// max(abs_gap, ratio * nearest) is occluded or behind a foreground edge, where the mask
// belongs to the foreground: rejected. With `bleed_check`, the mirror case too: a point
// nearer than its own segment's points around it by that gap lies in front of the surface
// the segment covers, where the mask bled over a foreground object (a wall's mask over a
// railing post): rejected, so that the post's views keep only the labels of its own mask.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "semesh/plugin.hpp"
#include "semesh/util/numeric.hpp"

namespace {

using namespace semesh;

class DepthDiscontinuity : public ProjectionFilter {
 public:
  explicit DepthDiscontinuity(const StageInit& init)
      : cell_(static_cast<int>(init.params.getInt("cell"))), ratio_(static_cast<float>(init.params.getDouble("ratio"))),
        gap_(static_cast<float>(init.params.getDouble("abs_gap"))), bleed_check_(init.params.getBool("bleed_check")) {
    // A thin segment's far points are its own bleeding onto the background (thin_segments
    // rejects those), not a sign that its near points are a foreground it covers.
    if (init.params.getBool("keep_thin"))
      for (const ClassInfo& c : init.classes.all())
        if (c.thin) thin_.push_back(c.id);
  }

  void filter(const PanopticMask& mask, ProjectedPoints& pts) override {
    const int gw = mask.segment_ids.cols / cell_ + 1, gh = mask.segment_ids.rows / cell_ + 1;
    zbuf_.assign(static_cast<std::size_t>(gw) * gh, std::numeric_limits<float>::infinity());
    auto cellOf = [&](std::size_t k) {
      const int cx = std::clamp(static_cast<int>(pts.pixels[k].x) / cell_, 0, gw - 1);
      const int cy = std::clamp(static_cast<int>(pts.pixels[k].y) / cell_, 0, gh - 1);
      return std::make_pair(cx, cy);
    };
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      const auto [cx, cy] = cellOf(k);
      float& z = zbuf_[static_cast<std::size_t>(cy) * gw + cx];
      z = std::min(z, pts.depths[k]);
    }
    std::int64_t rejected = 0;
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const auto [cx, cy] = cellOf(k);
      float nearest = std::numeric_limits<float>::infinity();
      for (int y = std::max(0, cy - 1); y <= std::min(gh - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(gw - 1, cx + 1); ++x) nearest = std::min(nearest, zbuf_[static_cast<std::size_t>(y) * gw + x]);
      if (pts.depths[k] - nearest > std::max(gap_, ratio_ * nearest)) {
        pts.keep[k] = 0;
        ++rejected;
      }
    }
    if (report_) report_->count("transfer.rejected_depth_discontinuity", rejected);
    if (bleed_check_) rejectBleeding(mask, pts, gw, gh, cellOf);
  }

 private:
  /// Points in front of their own segment's surface (see the file comment).
  template <class CellOf>
  void rejectBleeding(const PanopticMask& mask, ProjectedPoints& pts, int gw, int gh, const CellOf& cellOf) {
    const std::size_t n = pts.indices.size();
    // The points by cell (a counting sort), each with its segment id.
    cell_start_.assign(static_cast<std::size_t>(gw) * gh + 1, 0);
    segment_.resize(n);
    point_cell_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto [cx, cy] = cellOf(k);
      point_cell_[k] = static_cast<std::uint32_t>(cy * gw + cx);
      ++cell_start_[point_cell_[k] + 1];
      const int u = static_cast<int>(roundHalfAway(pts.pixels[k].x)), v = static_cast<int>(roundHalfAway(pts.pixels[k].y));
      segment_[k] = mask.segment_ids.at<std::int32_t>(v, u);
    }
    thin_segment_.clear();
    for (const PanopticSegment& s : mask.segments)
      if (std::find(thin_.begin(), thin_.end(), s.category_id) != thin_.end()) thin_segment_.push_back(static_cast<std::int32_t>(s.id));
    for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
    // Each cell's points as (segment, depth) side by side: the neighbourhood scan below
    // reads them in order instead of through the point indices.
    by_cell_.resize(n);
    fill_ = cell_start_;
    for (std::size_t k = 0; k < n; ++k) by_cell_[fill_[point_cell_[k]]++] = CellPoint{segment_[k], pts.depths[k]};
    std::int64_t rejected = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!pts.keep[k] || segment_[k] == 0) continue;
      if (std::find(thin_segment_.begin(), thin_segment_.end(), segment_[k]) != thin_segment_.end()) continue;
      const std::int32_t own = segment_[k];
      const int cx = static_cast<int>(point_cell_[k] % static_cast<std::uint32_t>(gw)), cy = static_cast<int>(point_cell_[k] / static_cast<std::uint32_t>(gw));
      float farthest = 0;
      for (int y = std::max(0, cy - 1); y <= std::min(gh - 1, cy + 1); ++y) {
        // The row's three cells are consecutive: one range of points.
        const std::size_t row = static_cast<std::size_t>(y) * gw;
        const std::uint32_t first = cell_start_[row + static_cast<std::size_t>(std::max(0, cx - 1))];
        const std::uint32_t last = cell_start_[row + static_cast<std::size_t>(std::min(gw - 1, cx + 1)) + 1];
        for (std::uint32_t e = first; e < last; ++e)
          if (by_cell_[e].segment == own) farthest = std::max(farthest, by_cell_[e].depth);
      }
      if (farthest - pts.depths[k] > std::max(gap_, ratio_ * pts.depths[k])) {
        pts.keep[k] = 0;
        ++rejected;
      }
    }
    if (report_) report_->count("transfer.rejected_bleeding", rejected);
  }

  int cell_;
  float ratio_, gap_;
  bool bleed_check_;
  std::vector<float> zbuf_;
  struct CellPoint {
    std::int32_t segment;
    float depth;
  };
  std::vector<std::uint32_t> cell_start_, fill_, point_cell_;
  std::vector<CellPoint> by_cell_;
  std::vector<std::int32_t> segment_, thin_segment_;
  std::vector<std::uint16_t> thin_;  ///< class ids whose segments the bleed check leaves alone
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("cell", 4, "z-buffer cell size [px]; the neighbourhood is 3x3 cells").range(1, 256),
          ParamSpec::real("ratio", 0.3, "relative depth gap that marks a discontinuity").range(0, 10),
          ParamSpec::real("abs_gap", 0.5, "absolute depth gap that marks a discontinuity [m]").range(0, 100),
          ParamSpec::boolean("bleed_check", true, "also reject points that far in front of their own segment's points around them"),
          ParamSpec::boolean("keep_thin", true, "the bleed check leaves segments of thin classes (class table thin: true) alone")};
}

}  // namespace

SEMESH_PLUGIN(DepthDiscontinuity, "depth_discontinuity", semesh::StageKind::ProjectionFilter,
              "rejects points behind a nearer surface around their pixel (occlusions, foreground edges)", schema)
