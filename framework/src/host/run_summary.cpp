// The human summary of a run: what was written first, then the scans and the speed; the
// timings and counters behind --verbose (every figure is in report.json either way).
#include <algorithm>
#include <iomanip>
#include <sstream>
#include <utility>
#include <vector>

#include <boost/filesystem.hpp>

#include "semesh/host/pipeline.hpp"
#include "semesh/report.hpp"

namespace semesh {

namespace {

namespace fs = boost::filesystem;

std::string humanBytes(std::uintmax_t bytes) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(1);
  if (bytes >= 1000u * 1000u) os << bytes / 1e6 << " MB";
  else if (bytes >= 1000u) os << bytes / 1e3 << " kB";
  else os << bytes << " B";
  return os.str();
}

/// "N while the odometry initialised, M late, ..." from report.json's scans_dropped.
std::string droppedReasons(const nlohmann::json& dropped) {
  static const std::vector<std::pair<const char*, const char*>> kReasons = {
      {"during_initialization", "while the odometry initialised"},
      {"outside_imu_span", "outside the IMU data"},
      {"outside_trajectory", "outside the trajectory file"},
      {"late", "late (older than a scan already used)"},
      {"empty", "empty"},
      {"nonfinite_pose", "with a non-finite pose"}};
  std::ostringstream os;
  std::int64_t explained_without_pose = 0;
  auto add = [&](std::int64_t n, const std::string& why) {
    if (n <= 0) return;
    os << (os.tellp() > 0 ? ", " : "") << n << " " << why;
  };
  for (const auto& [key, why] : kReasons) {
    const std::int64_t n = dropped.value(key, std::int64_t{0});
    add(n, why);
    if (std::string(key).rfind("outside", 0) == 0 || std::string(key) == "during_initialization") explained_without_pose += n;
  }
  add(dropped.value("without_pose", std::int64_t{0}) - explained_without_pose, "without a pose");
  return os.str();
}

/// The run's timings and counters (semesh run --verbose); all are in report.json too.
std::string formatDetails(const RunResult& r) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3);
  os << "  time per stage (s, total; source/masks run on the reader thread):\n";
  // The name column fits the longest stage or phase name, plus two spaces.
  const auto stage_times = r.report.stageTimes();
  std::size_t name_width = 18;
  for (const auto& kv : stage_times) name_width = std::max(name_width, kv.first.size());
  const int column = static_cast<int>(name_width) + 2;
  for (const auto& kv : stage_times)
    os << "    " << std::left << std::setw(column) << kv.first << std::right << std::setprecision(3) << kv.second << "\n";
  const auto per_scan = r.report.perScanMillis();
  if (!per_scan.empty()) {
    os << "  time per scan (ms: median / p95 / max):\n";
    for (const auto& kv : per_scan)
      os << "    " << std::left << std::setw(column) << kv.first << std::right << std::setprecision(2) << kv.second[0] << " / "
         << kv.second[1] << " / " << kv.second[2] << "\n";
  }
  const auto counters = r.report.counters();
  if (!counters.empty()) {
    os << "  counters:\n";
    for (const auto& kv : counters) os << "    " << std::left << std::setw(44) << kv.first << std::right << kv.second << "\n";
  }
  return os.str();
}

}  // namespace

std::string formatSummary(const RunResult& r, const std::string& out_dir, bool verbose) {
  const nlohmann::json report = r.report.toJson();
  std::ostringstream os;
  os << "semesh run summary" << (r.interrupted ? " (interrupted: what was built so far)" : "") << "\n";
  // What was written, first: that is what the run was for.
  std::vector<std::pair<std::string, std::string>> files;  // name, what
  for (const auto& [key, value] : report.items())
    if (key.rfind("exported.", 0) == 0 && value.is_string()) {
      const fs::path path(value.get<std::string>());
      boost::system::error_code ec;
      const auto size = fs::file_size(path, ec);
      std::string what = ec ? "" : humanBytes(size);
      if (path.extension() == ".ply" && report.contains("mesh"))
        what += "  " + std::to_string(report["mesh"].value("faces", 0)) + " triangles, " + std::to_string(report["mesh"].value("vertices", 0)) + " vertices";
      files.emplace_back(path.filename().string(), what);
    }
  if (!out_dir.empty()) {
    boost::system::error_code ec;
    const fs::path dir(out_dir);
    if (const auto size = fs::file_size(dir / "trajectory.tum", ec); !ec) files.emplace_back("trajectory.tum", humanBytes(size));
    if (fs::is_directory(dir / "labelled", ec)) {
      std::size_t n = 0;
      for (fs::directory_iterator it(dir / "labelled", ec), end; !ec && it != end; it.increment(ec)) ++n;
      files.emplace_back("labelled/", std::to_string(n) + " labelled scans");
    }
    files.emplace_back("report.json", "every figure of the run");
    os << "  wrote " << out_dir << (report.value("partial", false) ? " (partial)" : "") << ":\n";
    std::size_t width = 0;
    for (const auto& f : files) width = std::max(width, f.first.size());
    for (const auto& [name, what] : files) os << "    " << std::left << std::setw(static_cast<int>(width) + 2) << name << std::right << what << "\n";
  }
  os << "  scans                " << r.scans_processed << " integrated";
  if (report.contains("scans_dropped")) {
    const std::int64_t total = report["scans_dropped"].value("total", std::int64_t{0});
    if (total > 0) os << ", " << total << " skipped: " << droppedReasons(report["scans_dropped"]);
  }
  os << "\n";
  os << std::fixed << std::setprecision(2);
  os << "  real-time factor     " << (r.wall_seconds > 0 ? r.recording_seconds / r.wall_seconds : 0.0) << "x  ("
     << r.recording_seconds << " s of recording in " << r.wall_seconds << " s; peak memory " << std::setprecision(0)
     << peakRssBytes() / (1024.0 * 1024.0) << " MiB)\n";
  if (verbose) os << formatDetails(r);
  else os << "  time per stage and scan, and every counter: --verbose (or report.json)\n";
  return os.str();
}

}  // namespace semesh
