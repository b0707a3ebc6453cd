#include "semesh/eval/label_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <boost/filesystem.hpp>
#include <pcl/io/pcd_io.h>

#include "semesh/util/pcd_check.hpp"
#include "semesh/errors.hpp"
#include "semesh/point_types.hpp"

namespace semesh::eval {

namespace fs = boost::filesystem;

MapLabels::MapLabels(const SemanticMesh& mesh, std::vector<StampedPose> trajectory, const Eigen::Isometry3d& T_I_L, float max_distance)
    : face_label_(mesh.face_label), surface_(mesh), trajectory_(std::move(trajectory)), T_I_L_(T_I_L), max_distance_(max_distance) {}

std::optional<Eigen::Isometry3f> MapLabels::scanPose(Timestamp end) const {
  if (trajectory_.empty()) return std::nullopt;
  // TUM stamps are decimal seconds: parsed into a double they are off by up to a few hundred
  // ns, so the first and last scan's ends may fall just outside the span.
  constexpr Timestamp kStampSlack = 1000000;
  if (end < trajectory_.begin() && trajectory_.begin() - end <= kStampSlack) end = trajectory_.begin();
  if (end > trajectory_.end() && end - trajectory_.end() <= kStampSlack) end = trajectory_.end();
  const auto T_W_I = trajectory_.at(end);
  if (!T_W_I) return std::nullopt;
  return Eigen::Isometry3f((*T_W_I * T_I_L_).matrix().cast<float>());
}

std::uint16_t MapLabels::labelAt(const Eigen::Vector3f& p_W) const {
  const auto hit = surface_.closest(p_W, max_distance_);
  if (!(hit.distance <= max_distance_) || hit.face >= face_label_.size()) return kNoLabel;
  return face_label_[hit.face];
}

LabelMetrics evaluateLabels(const std::string& labelled_dir, const std::string& gt_dir, int columns, double rate_hz, const MapLabels* map) {
  if (!fs::is_directory(labelled_dir)) throw DataError(labelled_dir, "not a folder of labelled scans");
  if (!fs::is_directory(gt_dir)) throw DataError(gt_dir, "not a folder of ground-truth labels");
  if (columns <= 0 || rate_hz <= 0) {
    const fs::path meta = fs::path(gt_dir).parent_path() / "recording.json";
    std::ifstream in(meta.string());
    if (!in) throw DataError(meta.string(), "no recording.json beside the ground truth: give --columns and --rate");
    const auto j = nlohmann::json::parse(in);
    columns = j["lidar"]["columns"].get<int>();
    rate_hz = j["lidar"]["rate_hz"].get<double>();
  }
  const double col_ns = 1e9 / (rate_hz * columns);
  LabelMetrics m;
  std::vector<fs::path> files;
  for (fs::directory_iterator it(labelled_dir), end; it != end; ++it)
    if (it->path().extension() == ".pcd") files.push_back(it->path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const fs::path gt_file = fs::path(gt_dir) / (f.stem().string() + ".bin");
    std::ifstream gin(gt_file.string(), std::ios::binary);
    if (!gin) throw DataError(gt_file.string(), "no ground truth for labelled scan " + f.filename().string());
    std::vector<char> raw((std::istreambuf_iterator<char>(gin)), std::istreambuf_iterator<char>());
    const std::size_t n_gt = raw.size() / 12;
    LabelledCloud cloud;
    loadPcdChecked(f.string(), cloud);
    ++m.scans;
    std::optional<Eigen::Isometry3f> T_W_L;
    if (map) {
      // The file is named by the scan's first point; its points are expressed at its end.
      std::int64_t last = 0;
      for (const auto& p : cloud.points) last = std::max<std::int64_t>(last, p.t_ns);
      Timestamp first = 0;
      try {
        first = std::stoll(f.stem().string());
      } catch (const std::exception&) {
        throw DataError(f.string(), "the name is not a scan stamp in nanoseconds");
      }
      T_W_L = map->scanPose(first + last);
      if (!T_W_L) throw DataError(f.string(), "the scan's end lies outside the trajectory given with the map");
    }
    for (const auto& p : cloud.points) {
      ++m.points;
      const std::size_t col = static_cast<std::size_t>(std::llround(p.t_ns / col_ns));
      const std::size_t idx = static_cast<std::size_t>(p.ring) * static_cast<std::size_t>(columns) + col;
      if (idx >= n_gt) throw DataError(f.string(), "a point's ring / time does not fit the ground truth's layout");
      std::uint16_t gt;
      std::memcpy(&gt, raw.data() + idx * 12, 2);
      if (p.views == 0) continue;
      ++m.in_view;
      ++m.in_view_by_class[gt];
      std::uint16_t label = p.label;
      if (map) {
        label = map->labelAt(*T_W_L * p.getVector3fMap());
        if (label == kNoLabel) ++m.off_map;
      }
      if (label == kNoLabel) continue;
      ++m.labelled;
      m.correct += label == gt ? 1 : 0;
      ++m.confusion[gt][label];
    }
  }
  if (m.scans == 0) throw DataError(labelled_dir, "no labelled scans (<stamp>.pcd) in the folder");
  return m;
}

namespace {

/// One class's figures: its points (labelled, in view, right) and the points given its label.
struct ClassFigures {
  std::size_t labelled = 0, right = 0, in_view = 0, predicted = 0;
  double precision() const { return predicted ? double(right) / predicted : 0.0; }  ///< of the points given the label
  double recall() const { return in_view ? double(right) / in_view : 0.0; }          ///< of the class's in-view points
  double coverage() const { return in_view ? double(labelled) / in_view : 0.0; }     ///< labelled at all
  double accuracy() const { return labelled ? double(right) / labelled : 0.0; }      ///< right among the labelled
};

/// Every class that is in view, labelled or predicted.
std::map<std::uint16_t, ClassFigures> classFigures(const LabelMetrics& m) {
  std::map<std::uint16_t, ClassFigures> out;
  for (const auto& [gt, n] : m.in_view_by_class) out[gt].in_view = n;
  for (const auto& [gt, row] : m.confusion)
    for (const auto& [pred, n] : row) {
      out[gt].labelled += n;
      out[pred].predicted += n;
      if (pred == gt) out[gt].right += n;
    }
  return out;
}

}  // namespace

nlohmann::json LabelMetrics::toJson(const ClassTable& classes) const {
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [id, c] : classFigures(*this))
    per[classes.nameOf(id)] = {{"id", id},
                               {"in_view", c.in_view},
                               {"labelled", c.labelled},
                               {"right", c.right},
                               {"predicted", c.predicted},
                               {"precision", c.precision()},
                               {"recall", c.recall()},
                               {"coverage", c.coverage()},
                               {"accuracy", c.accuracy()}};
  nlohmann::json conf = nlohmann::json::object();
  for (const auto& [gt, row] : confusion)
    for (const auto& [pred, n] : row) conf[classes.nameOf(gt)][classes.nameOf(pred)] = n;
  return {{"scans", scans}, {"points", points}, {"in_view", in_view}, {"labelled", labelled}, {"precision", precision()},
          {"coverage", coverage()}, {"off_map", off_map}, {"per_class", per}, {"confusion", conf}};
}

std::string LabelMetrics::toText(const ClassTable& classes) const {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2);
  os << "scans " << scans << ", points " << points << ", in a camera's view " << in_view << ", labelled " << labelled << "\n";
  os << "precision " << 100 * precision() << " %, coverage " << 100 * coverage() << " %\n";
  if (off_map) os << off_map << " in-view points lie off the map (no face within the distance)\n";
  // precision: of the points given the class, right; recall: of its in-view points, given it.
  os << std::left << std::setw(14) << "class" << std::right << std::setw(10) << "in view" << std::setw(10) << "labelled" << std::setw(11)
     << "given it" << std::setw(11) << "precision" << std::setw(9) << "recall" << "\n";
  for (const auto& [id, c] : classFigures(*this))
    os << std::left << std::setw(14) << classes.nameOf(id) << std::right << std::setw(10) << c.in_view << std::setw(10) << c.labelled
       << std::setw(11) << c.predicted << std::setw(10) << 100 * c.precision() << "%" << std::setw(8) << 100 * c.recall() << "%\n";
  return os.str();
}

}  // namespace semesh::eval
