// ProjectionFilter `boundary_distance`: rejects points that fall within `min_distance`
// pixels of a segment border (a pixel of another segment or of void). With keep_thin, points
// on segments of thin classes (the class table's thin: true) are not tested: every pixel of
// a mask a few pixels wide is near its border.
#include <algorithm>
#include <cmath>
#include <deque>

#include <opencv2/imgproc.hpp>

#include "semesh/plugin.hpp"
#include "semesh/util/numeric.hpp"

namespace {

using namespace semesh;

class BoundaryDistance : public ProjectionFilter {
 public:
  explicit BoundaryDistance(const StageInit& init) : d_(static_cast<int>(init.params.getInt("min_distance"))) {
    if (init.params.getBool("keep_thin"))
      for (const ClassInfo& c : init.classes.all())
        if (c.thin) thin_.push_back(c.id);
    disc_ = cv::Mat::zeros(2 * d_ + 1, 2 * d_ + 1, CV_8U);
    for (int dy = -d_; dy <= d_; ++dy)
      for (int dx = -d_; dx <= d_; ++dx)
        if (dx * dx + dy * dy <= d_ * d_) disc_.at<std::uint8_t>(dy + d_, dx + d_) = 1;
  }

  void filter(const PanopticMask& mask, ProjectedPoints& pts) override {
    const cv::Mat& near = nearBorder(mask);
    std::int64_t rejected = 0;
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const int u = static_cast<int>(roundHalfAway(pts.pixels[k].x)), v = static_cast<int>(roundHalfAway(pts.pixels[k].y));
      if (near.at<std::uint8_t>(v, u)) {
        pts.keep[k] = 0;
        ++rejected;
      }
    }
    if (report_) report_->count("transfer.rejected_boundary_distance", rejected);
  }

 private:
  /// Pixels with another segment or void within min_distance (Euclidean; beyond the image
  /// edge is no border): where the disc's smallest and largest id differ. OpenCV's erode and
  /// dilate leave the outside of the image out of the minimum and maximum by default, and
  /// ids are exact in float below 2^24. Once per mask, not per point: a frame labels the
  /// three or so scans around it, so the last few masks are kept.
  const cv::Mat& nearBorder(const PanopticMask& mask) {
    // Keyed by the id image's buffer, which the entry holds on to: no other mask can have
    // it while the entry lives.
    for (const Band& b : bands_)
      if (b.ids.data == mask.segment_ids.data) return b.near;
    cv::Mat ids, lo, hi;
    mask.segment_ids.convertTo(ids, CV_32F);
    cv::erode(ids, lo, disc_);
    cv::dilate(ids, hi, disc_);
    cv::Mat near = lo != hi;
    // Pixels a point is never rejected on, cleared here once instead of tested per point:
    // void (no label anyway) and, with keep_thin, thin-class segments.
    near.setTo(0, mask.segment_ids == 0);
    for (const PanopticSegment& seg : mask.segments)
      if (std::find(thin_.begin(), thin_.end(), seg.category_id) != thin_.end())
        near.setTo(0, mask.segment_ids == static_cast<std::int32_t>(seg.id));
    if (bands_.size() == kBands) bands_.pop_front();
    bands_.push_back({mask.segment_ids, near});
    return bands_.back().near;
  }

  struct Band {
    cv::Mat ids;   ///< the mask's id image (shared, not copied)
    cv::Mat near;  ///< CV_8U, non-zero within min_distance of a border
  };
  static constexpr std::size_t kBands = 8;  ///< masks remembered (a few frames of each camera)

  int d_;
  std::vector<std::uint16_t> thin_;  ///< class ids whose segments are not tested
  cv::Mat disc_;                     ///< the window: offsets within min_distance
  std::deque<Band> bands_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("min_distance", 4, "points closer than this to a segment border are rejected [px]").range(0, 100),
          ParamSpec::boolean("keep_thin", true, "points on segments of thin classes (class table thin: true) are not tested")};
}

}  // namespace

SEMESH_PLUGIN(BoundaryDistance, "boundary_distance", semesh::StageKind::ProjectionFilter,
              "rejects points within a few pixels of a mask segment's border", schema)
