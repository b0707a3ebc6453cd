// ProjectionFilter `mask_erosion`: shrinks every mask segment by `kernel` pixels, so points
// near a segment's border (where masks bleed) find void and stay geometry-only. Segments of
// thin classes (the class table's thin: true) are kept whole with keep_thin: a railing post
// a few pixels wide would vanish under the kernel.
#include <opencv2/imgproc.hpp>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class MaskErosion : public ProjectionFilter {
 public:
  explicit MaskErosion(const StageInit& init) : kernel_(static_cast<int>(init.params.getInt("kernel"))) {
    if (init.params.getBool("keep_thin"))
      for (const ClassInfo& c : init.classes.all())
        if (c.thin) thin_.push_back(c.id);
  }

  void prepareMask(PanopticMask& mask) override {
    if (kernel_ <= 1 || mask.segment_ids.empty()) return;
    // A pixel keeps its segment only if its whole kernel window carries the same id: the
    // window's minimum and maximum id are equal (ids are exact in float below 2^24).
    cv::Mat ids;
    mask.segment_ids.convertTo(ids, CV_32F);
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kernel_, kernel_));
    cv::Mat lo, hi;
    cv::erode(ids, lo, k, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    cv::dilate(ids, hi, k, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    cv::Mat mixed = lo != hi;
    for (const PanopticSegment& seg : mask.segments)
      if (isThin(seg.category_id)) mixed.setTo(0, mask.segment_ids == static_cast<std::int32_t>(seg.id));
    mask.segment_ids.setTo(0, mixed);
  }

  void filter(const PanopticMask&, ProjectedPoints&) override {}  // all work is in prepareMask

 private:
  bool isThin(std::uint32_t category) const {
    for (std::uint16_t t : thin_)
      if (t == category) return true;
    return false;
  }

  int kernel_;
  std::vector<std::uint16_t> thin_;  ///< class ids kept whole
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("kernel", 3, "erosion kernel width [px] (3 removes one pixel at every border)").range(1, 101),
          ParamSpec::boolean("keep_thin", true, "segments of thin classes (class table thin: true) are not eroded")};
}

}  // namespace

SEMESH_PLUGIN(MaskErosion, "mask_erosion", semesh::StageKind::ProjectionFilter,
              "erodes every mask segment by a kernel so that labels do not bleed across borders", schema)
