// ProjectionFilter `boundary_distance`: rejects points that fall within `min_distance`
// pixels of a segment border (a pixel of another segment or of void). With keep_thin, points
// on segments of thin classes (the class table's thin: true) are not tested: every pixel of
// a mask a few pixels wide is near its border.
#include <cmath>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class BoundaryDistance : public ProjectionFilter {
 public:
  explicit BoundaryDistance(const StageInit& init) : d_(static_cast<int>(init.params.getInt("min_distance"))) {
    if (init.params.getBool("keep_thin"))
      for (const ClassInfo& c : init.classes.all())
        if (c.thin) thin_.push_back(c.id);
    for (int dy = -d_; dy <= d_; ++dy)
      for (int dx = -d_; dx <= d_; ++dx)
        if (dx * dx + dy * dy <= d_ * d_ && (dx || dy)) offsets_.emplace_back(dx, dy);
  }

  void filter(const PanopticMask& mask, ProjectedPoints& pts) override {
    const cv::Mat& ids = mask.segment_ids;
    std::int64_t rejected = 0;
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const int u = static_cast<int>(std::lround(pts.pixels[k].x)), v = static_cast<int>(std::lround(pts.pixels[k].y));
      const std::int32_t id = ids.at<std::int32_t>(v, u);
      if (id == 0) continue;  // void: no label anyway
      if (!thin_.empty() && onThinSegment(mask, id)) continue;
      bool near_border = false;
      for (const auto& o : offsets_) {
        const int x = u + o.first, y = v + o.second;
        if (x < 0 || y < 0 || x >= ids.cols || y >= ids.rows) continue;  // the image edge is no segment border
        if (ids.at<std::int32_t>(y, x) != id) {
          near_border = true;
          break;
        }
      }
      if (near_border) {
        pts.keep[k] = 0;
        ++rejected;
      }
    }
    if (report_) report_->count("transfer.rejected_boundary_distance", rejected);
  }

 private:
  bool onThinSegment(const PanopticMask& mask, std::int32_t id) const {
    const PanopticSegment* seg = mask.find(static_cast<std::uint32_t>(id));
    if (!seg) return false;
    for (std::uint16_t t : thin_)
      if (t == seg->category_id) return true;
    return false;
  }

  int d_;
  std::vector<std::uint16_t> thin_;  ///< class ids whose segments are not tested
  std::vector<std::pair<int, int>> offsets_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("min_distance", 4, "points closer than this to a segment border are rejected [px]").range(0, 100),
          ParamSpec::boolean("keep_thin", true, "points on segments of thin classes (class table thin: true) are not tested")};
}

}  // namespace

SEMESH_PLUGIN(BoundaryDistance, "boundary_distance", semesh::StageKind::ProjectionFilter,
              "rejects points within a few pixels of a mask segment's border", schema)
