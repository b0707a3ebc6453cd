// MaskSource `coco_panoptic`: panoptic masks in the COCO panoptic format that OneFormer,
// Mask2Former and Detectron2 write: <stamp_ns>.png (segment id = R + 256 G + 256^2 B,
// 0 = void) with <stamp_ns>.json {"segments_info": [{id, category_id, isthing, score}]}.
#include <fstream>
#include <mutex>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "semesh/plugin.hpp"
#include "semesh/util/image_codec.hpp"
#include "semesh/util/stamped_files.hpp"

namespace {

using namespace semesh;
namespace fs = boost::filesystem;

class CocoPanopticMasks : public MaskSource {
 public:
  explicit CocoPanopticMasks(const StageInit& init)
      : classes_(init.classes), tolerance_(fromSeconds(init.params.getDouble("tolerance"))) {
    const std::string root = init.params.getPath("path");
    if (!fs::is_directory(root)) throw init.params.error("path", "'" + root + "' is not a folder");
    std::vector<std::string> names;
    for (const auto& c : init.calibration.cameras) names.push_back(c.name);
    if (names.empty()) names.push_back("cam0");
    for (const auto& c : init.calibration.cameras) sizes_.emplace_back(c.intrinsics.width, c.intrinsics.height);
    for (const auto& folder : cameraFolders(root, names)) index_.emplace_back(folder, std::vector<std::string>{".png"});
    std::size_t total = 0;
    for (const auto& i : index_) total += i.size();
    if (total == 0) throw init.params.error("path", "no <stamp>.png masks in '" + root + "' (or its camera folders " + names.front() + ", ...)");
    checkCategories(init.params, root);
  }

  bool readsImagePixels() const override { return false; }  // the mask is read by the frame's stamp

  std::shared_ptr<const PanopticMask> maskFor(const CameraFrame& frame) override {
    if (frame.camera_index < 0 || frame.camera_index >= static_cast<int>(index_.size())) return nullptr;
    const auto png = index_[static_cast<std::size_t>(frame.camera_index)].nearest(frame.stamp, tolerance_);
    if (!png) return nullptr;
    auto mask = std::make_shared<PanopticMask>();
    mask->stamp = frame.stamp;
    mask->camera_index = frame.camera_index;
    // The segments first: the pixels are decoded in one pass that also voids the ids the
    // JSON does not list.
    const std::string json_path = fs::path(*png).replace_extension(".json").string();
    readSegments(json_path, *mask);
    const cv::Mat rgb = readImageFile(*png, ImageChannels::Color);
    if (frame.camera_index < static_cast<int>(sizes_.size())) {
      const auto& sz = sizes_[static_cast<std::size_t>(frame.camera_index)];
      if (rgb.cols != sz.first || rgb.rows != sz.second)
        throw DataError(*png, "mask is " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) + " but camera " +
                                  std::to_string(frame.camera_index) + " is " + std::to_string(sz.first) + "x" + std::to_string(sz.second));
    }
    decodeSegmentIds(rgb, json_path, *mask);
    return mask;
  }

 private:
  void readSegments(const std::string& json_path, PanopticMask& mask) {
    std::ifstream in(json_path);
    if (!in) throw DataError(json_path, "the mask's segments file is missing (expected beside its PNG)");
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw DataError(json_path, std::string("malformed JSON: ") + e.what());
    }
    const nlohmann::json* segs = j.is_array() ? &j : (j.contains("segments_info") ? &j["segments_info"] : nullptr);
    if (!segs || !segs->is_array()) throw DataError(json_path, "expected {\"segments_info\": [...]}");
    for (const auto& s : *segs) {
      if (!s.is_object() || !s.contains("id") || !s.contains("category_id") || !s["id"].is_number_integer() || !s["category_id"].is_number_integer())
        throw DataError(json_path, "a segment needs integer 'id' and 'category_id'");
      PanopticSegment seg;
      seg.id = s["id"].get<std::uint32_t>();
      const long long cat = s["category_id"].get<long long>();
      if (cat < 0 || cat >= 65535) throw DataError(json_path, "category_id " + std::to_string(cat) + " is out of range");
      seg.category_id = static_cast<std::uint32_t>(cat);
      if (!classes_.find(static_cast<std::uint16_t>(cat))) {
        if (classes_.closed())
          throw DataError(json_path, "category_id " + std::to_string(cat) + " is not in the class table (" + classes_.source() + ")");
        if (report_) report_->count("masks.segments_unknown_class");
      }
      seg.is_thing = s.value("isthing", 0) != 0;
      seg.score = s.contains("score") && s["score"].is_number() ? s["score"].get<float>() : 1.0f;
      mask.segments.push_back(seg);
    }
  }

  /// Segment ids from the PNG's colours (id = R + 256 G + 256^2 B); a pixel whose id the
  /// JSON does not list is void, and counted.
  void decodeSegmentIds(const cv::Mat& rgb, const std::string& json_path, PanopticMask& mask) {
    mask.segment_ids.create(rgb.rows, rgb.cols, CV_32S);
    std::size_t unknown = 0;
    std::int32_t last_id = 0;
    bool last_known = true;  // id 0 (void) is always "known"
    for (int v = 0; v < rgb.rows; ++v) {
      const cv::Vec3b* src = rgb.ptr<cv::Vec3b>(v);
      std::int32_t* dst = mask.segment_ids.ptr<std::int32_t>(v);
      for (int u = 0; u < rgb.cols; ++u) {
        std::int32_t id = src[u][2] + 256 * src[u][1] + 65536 * src[u][0];  // OpenCV: B, G, R
        if (id != last_id) {
          last_id = id;
          last_known = id == 0 || mask.find(static_cast<std::uint32_t>(id)) != nullptr;
        }
        if (!last_known) {
          id = 0;
          ++unknown;
        }
        dst[u] = id;
      }
    }
    if (unknown && report_) {
      report_->count("masks.pixels_with_unlisted_segment", static_cast<std::int64_t>(unknown));
      report_->warnOnce("coco.unlisted", "mask pixels whose segment id is not in the JSON were treated as void (e.g. " + json_path + ")");
    }
  }

  void checkCategories(const ParamSet& p, const std::string& root) {
    std::string cat_file = p.getPath("categories");
    if (cat_file.empty()) cat_file = (fs::path(root) / "categories.json").string();
    std::ifstream in(cat_file);
    if (!in) return;  // optional: the class table is the authority
    nlohmann::json cats;
    try {
      in >> cats;
    } catch (const nlohmann::json::exception& e) {
      throw DataError(cat_file, std::string("malformed JSON: ") + e.what());
    }
    if (!cats.is_array()) throw DataError(cat_file, "expected a list of {id, name, isthing}");
    for (const auto& c : cats) {
      if (!c.is_object() || !c.contains("id") || !c["id"].is_number_integer()) throw DataError(cat_file, "every category needs an integer id");
      const auto id = c["id"].get<long long>();
      const std::string name = c.value("name", "");
      const ClassInfo* known = id >= 0 && id < 65535 ? classes_.find(static_cast<std::uint16_t>(id)) : nullptr;
      if (known && !name.empty() && known->name != name)
        throw DataError(cat_file, "category " + std::to_string(id) + " is '" + name + "' but the class table (" + classes_.source() +
                                      ") calls it '" + known->name + "': the masks use another label space");
    }
  }

  const ClassTable& classes_;
  Timestamp tolerance_;
  std::vector<StampedFiles> index_;
  std::vector<std::pair<int, int>> sizes_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::path("path", "", "folder of <stamp_ns>.png + .json masks (or one sub-folder per camera: cam0, cam1, ...)").mandatory(),
          ParamSpec::real("tolerance", 0.005, "largest stamp difference between a frame and its mask [s]").range(0, 10),
          ParamSpec::path("categories", "", "categories.json checked against the class table (default: <path>/categories.json if present)")};
}

}  // namespace

SEMESH_PLUGIN(CocoPanopticMasks, "coco_panoptic", semesh::StageKind::MaskSource,
              "COCO-panoptic PNG + JSON masks written by panoptic models, matched by stamp", schema)
