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

LabelMetrics evaluateLabels(const std::string& labelled_dir, const std::string& gt_dir, int columns, double rate_hz) {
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
      if (p.label == kNoLabel) continue;
      ++m.labelled;
      m.correct += p.label == gt ? 1 : 0;
      ++m.confusion[gt][p.label];
    }
  }
  if (m.scans == 0) throw DataError(labelled_dir, "no labelled scans (<stamp>.pcd) in the folder");
  return m;
}

namespace {

/// Labelled points of ground-truth class `row` and how many of them are right.
std::pair<std::size_t, std::size_t> rowTotals(std::uint16_t gt, const std::map<std::uint16_t, std::size_t>& row) {
  std::size_t total = 0, right = 0;
  for (const auto& [pred, n] : row) {
    total += n;
    right += pred == gt ? n : 0;
  }
  return {total, right};
}

}  // namespace

nlohmann::json LabelMetrics::toJson(const ClassTable& classes) const {
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [gt, row] : confusion) {
    const auto [total, right] = rowTotals(gt, row);
    const auto iv = in_view_by_class.count(gt) ? in_view_by_class.at(gt) : 0;
    per[classes.nameOf(gt)] = {{"id", gt}, {"labelled", total}, {"in_view", iv}, {"precision", total ? double(right) / total : 0.0},
                               {"coverage", iv ? double(total) / iv : 0.0}};
  }
  nlohmann::json conf = nlohmann::json::object();
  for (const auto& [gt, row] : confusion)
    for (const auto& [pred, n] : row) conf[classes.nameOf(gt)][classes.nameOf(pred)] = n;
  return {{"scans", scans}, {"points", points}, {"in_view", in_view}, {"labelled", labelled}, {"precision", precision()},
          {"coverage", coverage()}, {"per_class", per}, {"confusion", conf}};
}

std::string LabelMetrics::toText(const ClassTable& classes) const {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2);
  os << "scans " << scans << ", points " << points << ", in a camera's view " << in_view << ", labelled " << labelled << "\n";
  os << "precision " << 100 * precision() << " %, coverage " << 100 * coverage() << " %\n";
  os << std::left << std::setw(14) << "class" << std::right << std::setw(10) << "in view" << std::setw(10) << "labelled" << std::setw(12)
     << "precision" << std::setw(10) << "coverage" << "\n";
  for (const auto& [gt, row] : confusion) {
    const auto [total, right] = rowTotals(gt, row);
    const auto iv = in_view_by_class.count(gt) ? in_view_by_class.at(gt) : 0;
    os << std::left << std::setw(14) << classes.nameOf(gt) << std::right << std::setw(10) << iv << std::setw(10) << total << std::setw(11)
       << (total ? 100.0 * right / total : 0.0) << "%" << std::setw(9) << (iv ? 100.0 * total / iv : 0.0) << "%\n";
  }
  return os.str();
}

}  // namespace semesh::eval
