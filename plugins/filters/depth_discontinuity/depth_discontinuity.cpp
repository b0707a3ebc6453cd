// ProjectionFilter `depth_discontinuity`: a z-buffer of the projected points on a grid of
// `cell` pixels; a point deeper than the nearest point around its pixel by more than
// max(abs_gap, ratio * nearest) is occluded or behind a foreground edge, where the mask
// belongs to the foreground: rejected.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class DepthDiscontinuity : public ProjectionFilter {
 public:
  explicit DepthDiscontinuity(const StageInit& init)
      : cell_(static_cast<int>(init.params.getInt("cell"))), ratio_(static_cast<float>(init.params.getDouble("ratio"))),
        gap_(static_cast<float>(init.params.getDouble("abs_gap"))) {}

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
  }

 private:
  int cell_;
  float ratio_, gap_;
  std::vector<float> zbuf_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("cell", 4, "z-buffer cell size [px]; the neighbourhood is 3x3 cells").range(1, 256),
          ParamSpec::real("ratio", 0.3, "relative depth gap that marks a discontinuity").range(0, 10),
          ParamSpec::real("abs_gap", 0.5, "absolute depth gap that marks a discontinuity [m]").range(0, 100)};
}

}  // namespace

SEMESH_PLUGIN(DepthDiscontinuity, "depth_discontinuity", semesh::StageKind::ProjectionFilter,
              "rejects points behind a nearer surface around their pixel (occlusions, foreground edges)", schema)
