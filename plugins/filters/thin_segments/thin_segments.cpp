// ProjectionFilter `thin_segments`: acceptance for the segments of thin classes (railings,
// bannisters, poles: the class table's thin: true), which the border filters must leave
// alone (mask_erosion and boundary_distance with keep_thin) because every pixel of a mask a
// few pixels wide is near its border. In their place, two tests that a thin structure
// passes and the masks' typical errors do not:
//  - width: a pixel's distance to the segment's edge, times depth over focal length, is the
//    structure's half-width there in metres. A thin-class segment of which a share of the
//    points lies wider than `max_half_width` is a blob given the wrong class (a bench called
//    a railing): all its points are rejected; elsewhere a point wider than it is rejected.
//  - depth: a thin structure stands in front of what is behind it. Where its mask bled onto
//    the background, the points lie deeper than the segment's own nearest point within
//    `window` pixels by more than max(max_depth_gap, depth_ratio * depth): rejected. The
//    window is wide because a 32-beam LiDAR's rings are ten pixels apart in the image: the
//    structure's own points are few, the background's many.
//  - in front: so is a thin structure's point itself, in front of the background around it:
//    the farthest point within the window lies deeper than it by that gap. A point of the
//    background the mask bled onto, with no point of the structure near enough for the
//    depth test, has only its own surface around it: rejected. (A post's foot, where the
//    floor around it lies at its depth, is lost with it; the map's other views of the post
//    make up for it.)
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "semesh/plugin.hpp"
#include "semesh/util/numeric.hpp"

namespace {

using namespace semesh;

class ThinSegments : public ProjectionFilter {
 public:
  explicit ThinSegments(const StageInit& init)
      : min_score_(static_cast<float>(init.params.getDouble("min_score"))),
        max_half_width_(static_cast<float>(init.params.getDouble("max_half_width"))),
        wide_share_(static_cast<float>(init.params.getDouble("wide_share"))),
        max_gap_(static_cast<float>(init.params.getDouble("max_depth_gap"))),
        ratio_(static_cast<float>(init.params.getDouble("depth_ratio"))),
        cell_(std::max(1, static_cast<int>(init.params.getInt("window")) / 3)) {
    for (const ClassInfo& c : init.classes.all())
      if (c.thin) thin_classes_.push_back(c.id);
    for (const auto& cam : init.calibration.cameras) focal_.push_back(static_cast<float>(0.5 * (cam.intrinsics.fx + cam.intrinsics.fy)));
  }

  void filter(const PanopticMask& mask, ProjectedPoints& pts) override {
    const cv::Mat& ids = mask.segment_ids;
    std::vector<std::uint32_t> thin_ids;
    std::vector<std::uint32_t> unsure_ids;
    for (const PanopticSegment& s : mask.segments)
      if (std::find(thin_classes_.begin(), thin_classes_.end(), s.category_id) != thin_classes_.end())
        (s.score < min_score_ ? unsure_ids : thin_ids).push_back(s.id);
    rejectUnsure(mask, unsure_ids, pts);
    if (thin_ids.empty() || ids.empty()) return;
    if (mask.camera_index < 0 || static_cast<std::size_t>(mask.camera_index) >= focal_.size()) return;
    const float focal = focal_[static_cast<std::size_t>(mask.camera_index)];

    const EdgeDistance& edge = edgeDistance(mask, thin_ids);
    const cv::Mat &on_thin = edge.on_thin, &to_edge = edge.to_edge;

    // Per thin segment: its points, and how many lie wider than a thin structure.
    thin_points_.clear();
    wide_.assign(thin_ids.size(), 0);
    total_.assign(thin_ids.size(), 0);
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const int u = static_cast<int>(roundHalfAway(pts.pixels[k].x)), v = static_cast<int>(roundHalfAway(pts.pixels[k].y));
      if (!on_thin.at<std::uint8_t>(v, u)) continue;
      const auto seg = static_cast<std::size_t>(std::find(thin_ids.begin(), thin_ids.end(), static_cast<std::uint32_t>(ids.at<std::int32_t>(v, u))) -
                                                thin_ids.begin());
      const float half_width = to_edge.at<float>(v, u) * pts.depths[k] / focal;
      const bool wide = half_width > max_half_width_;
      thin_points_.push_back({k, seg, wide});
      ++total_[seg];
      wide_[seg] += wide;
    }
    buildDepthBuffers(ids, thin_ids.size(), pts);
    std::int64_t blob = 0, wide = 0, behind = 0, flat = 0;
    for (const ThinPoint& t : thin_points_) {
      std::uint8_t& keep = pts.keep[t.k];
      if (static_cast<float>(wide_[t.seg]) > wide_share_ * static_cast<float>(total_[t.seg])) {
        keep = 0;
        ++blob;
      } else if (t.wide) {
        keep = 0;
        ++wide;
      } else if (pts.depths[t.k] - nearestAround(t.seg, pts.pixels[t.k]) > gapAt(pts.depths[t.k])) {
        keep = 0;
        ++behind;
      } else if (farthestAround(pts.pixels[t.k]) - pts.depths[t.k] <= gapAt(pts.depths[t.k])) {
        keep = 0;
        ++flat;
      }
    }
    if (report_) {
      report_->count("transfer.rejected_thin_blob", blob);
      report_->count("transfer.rejected_thin_wide", wide);
      report_->count("transfer.rejected_thin_behind", behind);
      report_->count("transfer.rejected_thin_not_in_front", flat);
    }
  }

 private:
  /// Thin segments skip the border filters, so a doubtful one (below min_score) gives nothing.
  void rejectUnsure(const PanopticMask& mask, const std::vector<std::uint32_t>& unsure, ProjectedPoints& pts) {
    if (unsure.empty()) return;
    std::int64_t rejected = 0;
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const int u = static_cast<int>(roundHalfAway(pts.pixels[k].x)), v = static_cast<int>(roundHalfAway(pts.pixels[k].y));
      const auto id = static_cast<std::uint32_t>(mask.segment_ids.at<std::int32_t>(v, u));
      if (std::find(unsure.begin(), unsure.end(), id) == unsure.end()) continue;
      pts.keep[k] = 0;
      ++rejected;
    }
    if (report_) report_->count("transfer.rejected_thin_unsure", rejected);
  }

  /// Every thin-segment pixel's distance to the nearest pixel of anything else. It depends
  /// on the mask alone and a frame labels the three or so scans around it: the last few
  /// masks' are kept.
  struct EdgeDistance {
    cv::Mat ids;      ///< the mask's id image (shared, not copied): the key
    cv::Mat on_thin;  ///< CV_8U, 255 on thin segments
    cv::Mat to_edge;  ///< CV_32F [px]
  };
  const EdgeDistance& edgeDistance(const PanopticMask& mask, const std::vector<std::uint32_t>& thin_ids) {
    // The entry holds on to the id image's buffer, so no other mask can have it meanwhile.
    for (const EdgeDistance& e : edges_)
      if (e.ids.data == mask.segment_ids.data) return e;
    EdgeDistance e{mask.segment_ids, cv::Mat::zeros(mask.segment_ids.size(), CV_8U), {}};
    for (std::uint32_t id : thin_ids) e.on_thin.setTo(255, mask.segment_ids == static_cast<std::int32_t>(id));
    cv::distanceTransform(e.on_thin, e.to_edge, cv::DIST_L2, 3);
    if (edges_.size() == kEdges) edges_.pop_front();
    edges_.push_back(std::move(e));
    return edges_.back();
  }
  static constexpr std::size_t kEdges = 8;

  struct ThinPoint {
    std::size_t k, seg;
    bool wide;
  };

  /// Per thin segment, the nearest depth of its points in each `cell` x `cell` pixel cell.
  void buildDepthBuffers(const cv::Mat& ids, std::size_t segments, const ProjectedPoints& pts) {
    gw_ = ids.cols / cell_ + 1;
    gh_ = ids.rows / cell_ + 1;
    cells_ = static_cast<std::size_t>(gw_) * static_cast<std::size_t>(gh_);
    zbuf_.assign(cells_ * segments, std::numeric_limits<float>::infinity());
    for (const ThinPoint& t : thin_points_) {
      float& z = zbuf_[t.seg * cells_ + cellIndex(cellOf(pts.pixels[t.k]))];
      z = std::min(z, pts.depths[t.k]);
    }
    far_.assign(cells_, 0.0f);
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      float& z = far_[cellIndex(cellOf(pts.pixels[k]))];
      z = std::max(z, pts.depths[k]);
    }
  }
  float gapAt(float depth) const { return std::max(max_gap_, ratio_ * depth); }
  /// The farthest projected point (of any segment) in the window around a pixel.
  float farthestAround(const cv::Point2f& px) const {
    const auto [cx, cy] = cellOf(px);
    float farthest = 0;
    for (int y = std::max(0, cy - 1); y <= std::min(gh_ - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(gw_ - 1, cx + 1); ++x) farthest = std::max(farthest, far_[cellIndex({x, y})]);
    return farthest;
  }
  std::pair<int, int> cellOf(const cv::Point2f& px) const {
    return {std::clamp(static_cast<int>(px.x) / cell_, 0, gw_ - 1), std::clamp(static_cast<int>(px.y) / cell_, 0, gh_ - 1)};
  }
  std::size_t cellIndex(std::pair<int, int> c) const { return static_cast<std::size_t>(c.second) * static_cast<std::size_t>(gw_) + static_cast<std::size_t>(c.first); }
  float nearestAround(std::size_t seg, const cv::Point2f& px) const {
    const float* zbuf = zbuf_.data() + seg * cells_;
    const auto [cx, cy] = cellOf(px);
    float nearest = std::numeric_limits<float>::infinity();
    for (int y = std::max(0, cy - 1); y <= std::min(gh_ - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(gw_ - 1, cx + 1); ++x) nearest = std::min(nearest, zbuf[cellIndex({x, y})]);
    return nearest;
  }

  float min_score_, max_half_width_, wide_share_, max_gap_, ratio_;
  int cell_;  ///< a third of the window
  std::size_t cells_ = 0;
  std::vector<std::uint16_t> thin_classes_;
  std::vector<float> focal_;  ///< per camera [px]
  std::deque<EdgeDistance> edges_;
  std::vector<ThinPoint> thin_points_;
  std::vector<std::size_t> wide_, total_;
  int gw_ = 0, gh_ = 0;
  std::vector<float> zbuf_;  ///< per thin segment and cell: its nearest point
  std::vector<float> far_;   ///< per cell: the farthest point of any segment
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("min_score", 0.5, "thin-class segments scoring lower give no label (they skip the border filters)").range(0, 1),
          ParamSpec::real("max_half_width", 0.1, "a thin structure's half-width is at most this [m]").range(0.001, 10),
          ParamSpec::real("wide_share", 0.2, "a thin-class segment with more of its points wider than that is a mislabelled blob").range(0, 1),
          ParamSpec::real("max_depth_gap", 0.3, "a thin structure's points lie within this of its nearest point around them [m]").range(0, 100),
          ParamSpec::real("depth_ratio", 0.1, "... or within this share of their depth, whichever is more").range(0, 10),
          ParamSpec::integer("window", 24, "the neighbourhood searched for the segment's nearest point [px]").range(3, 768)};
}

}  // namespace

SEMESH_PLUGIN(ThinSegments, "thin_segments", semesh::StageKind::ProjectionFilter,
              "accepts the points of thin-class segments (railings, posts) by their metric width and their depth", schema)
