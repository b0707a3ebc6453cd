// MaskSource `label_image`: a single-channel class-id PNG per frame (8 or 16 bit), with an
// optional instance-id PNG beside it. Segments are the (class, instance) pairs present.
#include <map>


#include "semesh/plugin.hpp"
#include "semesh/util/image_codec.hpp"
#include "semesh/util/stamped_files.hpp"

namespace {

using namespace semesh;

class LabelImageMasks : public MaskSource {
 public:
  explicit LabelImageMasks(const StageInit& init)
      : classes_(init.classes), tolerance_(fromSeconds(init.params.getDouble("tolerance"))),
        offset_(static_cast<int>(init.params.getInt("id_offset"))), void_value_(static_cast<int>(init.params.getInt("void_value"))) {
    std::vector<std::string> names;
    for (const auto& c : init.calibration.cameras) names.push_back(c.name);
    if (names.empty()) names.push_back("cam0");
    for (const auto& c : init.calibration.cameras) sizes_.emplace_back(c.intrinsics.width, c.intrinsics.height);
    const std::string root = init.params.getPath("path");
    for (const auto& f : cameraFolders(root, names)) labels_.emplace_back(f, std::vector<std::string>{".png"});
    const std::string inst = init.params.getPath("instance_path");
    if (!inst.empty())
      for (const auto& f : cameraFolders(inst, names)) instances_.emplace_back(f, std::vector<std::string>{".png"});
    std::size_t total = 0;
    for (const auto& l : labels_) total += l.size();
    if (total == 0) throw init.params.error("path", "no <stamp>.png label images in '" + root + "'");
  }

  bool readsImagePixels() const override { return false; }  // the labels are read by the frame's stamp

  std::shared_ptr<const PanopticMask> maskFor(const CameraFrame& frame) override {
    const auto cam = static_cast<std::size_t>(frame.camera_index);
    if (frame.camera_index < 0 || cam >= labels_.size()) return nullptr;
    const auto file = labels_[cam].nearest(frame.stamp, tolerance_);
    if (!file) return nullptr;
    const cv::Mat labels = readImageFile(*file, ImageChannels::Gray);
    if (labels.channels() != 1) throw DataError(*file, "a label image has one channel");
    if (cam < sizes_.size() && (labels.cols != sizes_[cam].first || labels.rows != sizes_[cam].second))
      throw DataError(*file, "label image is " + std::to_string(labels.cols) + "x" + std::to_string(labels.rows) + " but camera " +
                                 std::to_string(cam) + " is " + std::to_string(sizes_[cam].first) + "x" + std::to_string(sizes_[cam].second));
    cv::Mat inst;
    if (cam < instances_.size()) {
      if (const auto ifile = instances_[cam].nearest(frame.stamp, tolerance_)) {
        inst = readImageFile(*ifile, ImageChannels::Gray);
        if (inst.size() != labels.size()) throw DataError(*ifile, "instance image is missing, unreadable or of another size than " + *file);
      }
    }
    auto mask = std::make_shared<PanopticMask>();
    mask->stamp = frame.stamp;
    mask->camera_index = frame.camera_index;
    mask->segment_ids = cv::Mat::zeros(labels.size(), CV_32S);
    std::map<std::uint64_t, std::uint32_t> ids;
    for (int v = 0; v < labels.rows; ++v)
      for (int u = 0; u < labels.cols; ++u) {
        const int raw = labels.depth() == CV_16U ? labels.at<std::uint16_t>(v, u) : labels.at<std::uint8_t>(v, u);
        if (raw == void_value_) continue;
        const int cls = raw - offset_;
        if (cls < 0 || cls >= 65535) continue;
        if (!classes_.find(static_cast<std::uint16_t>(cls))) {
          if (classes_.closed()) throw DataError(*file, "class id " + std::to_string(cls) + " is not in the class table (" + classes_.source() + ")");
          if (report_) report_->count("masks.pixels_unknown_class");
        }
        const std::uint32_t instance = inst.empty() ? 0u : static_cast<std::uint32_t>(inst.depth() == CV_16U ? inst.at<std::uint16_t>(v, u) : inst.at<std::uint8_t>(v, u));
        const std::uint64_t key = (static_cast<std::uint64_t>(cls) << 32) | instance;
        auto it = ids.find(key);
        if (it == ids.end()) {
          it = ids.emplace(key, static_cast<std::uint32_t>(ids.size() + 1)).first;
          const ClassInfo* info = classes_.find(static_cast<std::uint16_t>(cls));
          mask->segments.push_back(PanopticSegment{it->second, static_cast<std::uint32_t>(cls), instance != 0 || (info && info->is_thing), 1.0f});
        }
        mask->segment_ids.at<std::int32_t>(v, u) = static_cast<std::int32_t>(it->second);
      }
    return mask;
  }

 private:
  const ClassTable& classes_;
  Timestamp tolerance_;
  int offset_, void_value_;
  std::vector<StampedFiles> labels_, instances_;
  std::vector<std::pair<int, int>> sizes_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::path("path", "", "folder of <stamp_ns>.png class-id images (or per-camera sub-folders)").mandatory(),
          ParamSpec::path("instance_path", "", "folder of <stamp_ns>.png instance-id images (optional)"),
          ParamSpec::real("tolerance", 0.005, "largest stamp difference between a frame and its image [s]").range(0, 10),
          ParamSpec::integer("id_offset", 0, "pixel value = class id + id_offset (1 for 1-based label maps)").range(-65535, 65535),
          ParamSpec::integer("void_value", 65535, "pixel value meaning 'no label' (often 0 or 255)").range(0, 65535)};
}

}  // namespace

SEMESH_PLUGIN(LabelImageMasks, "label_image", semesh::StageKind::MaskSource,
              "single-channel class-id PNGs (8/16 bit) with optional instance PNGs, matched by stamp", schema)
