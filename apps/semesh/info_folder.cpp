// semesh info on a folder recording: the `folder` source's layout (lidar/, imu.csv,
// camera folders) or a KITTI sequence (velodyne/, times.txt, poses.txt, calib.txt,
// image_N/), with counts, time span and rates, and the settings the folder source and the
// trajectory file will choose from it.
#include "info_folder.hpp"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <pcl/io/pcd_io.h>

#include "semesh/errors.hpp"
#include "semesh/util/kitti_sequence.hpp"
#include "semesh/util/stamped_files.hpp"
#include "semesh/util/trajectory.hpp"

namespace semesh::cli {

namespace {

namespace fs = boost::filesystem;

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

double seconds(Timestamp t) { return static_cast<double>(t) / kNsPerSecond; }

std::vector<fs::path> filesWith(const fs::path& dir, const std::vector<std::string>& exts) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (fs::directory_iterator it(dir), end; it != end; ++it)
    if (std::find(exts.begin(), exts.end(), it->path().extension().string()) != exts.end()) out.push_back(it->path());
  std::sort(out.begin(), out.end());
  return out;
}

/// "N scans, a to b s, r Hz" for a sorted list of stamps.
nlohmann::json stampsJson(const std::vector<Timestamp>& t) {
  nlohmann::json j = {{"count", t.size()}};
  if (t.empty()) return j;
  j["first_s"] = seconds(t.front());
  j["last_s"] = seconds(t.back());
  j["rate_hz"] = t.size() > 1 ? (t.size() - 1) / seconds(t.back() - t.front()) : 0.0;
  return j;
}

std::string stampsText(const nlohmann::json& j) {
  std::string s = std::to_string(j["count"].get<std::size_t>());
  if (!j.contains("first_s")) return s;
  s += ", " + fixed(j["first_s"].get<double>(), 3) + " to " + fixed(j["last_s"].get<double>(), 3) + " s";
  if (j["rate_hz"].get<double>() > 0) s += ", " + fixed(j["rate_hz"].get<double>(), 1) + " Hz";
  return s;
}

/// The point fields of a scan file and what the decoder makes of them.
std::string scanFields(const fs::path& scan) {
  if (scan.extension() == ".bin") return "x y z intensity (KITTI float32 records); per-point time: none";
  if (scan.extension() != ".pcd") return "(a PLY scan: fields as in its header)";
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, type = 0;
  unsigned int offset = 0;
  if (pcl::PCDReader().readHeader(scan.string(), header, origin, orientation, version, type, offset) < 0)
    throw DataError(scan.string(), "cannot read the PCD header");
  std::string s, time, ring;
  for (const auto& f : header.fields) {
    s += (s.empty() ? "" : " ") + f.name;
    for (const char* t : {"t", "time", "timestamp", "time_sec", "offset_time"})
      if (f.name == t && time.empty()) time = f.name;
    for (const char* r : {"ring", "laser_id", "line"})
      if (f.name == r && ring.empty()) ring = f.name;
  }
  return s + "; " + std::to_string(header.width * header.height) + " points; per-point time: " + (time.empty() ? "none" : time) +
         "; ring: " + (ring.empty() ? "none" : ring);
}

nlohmann::json kittiInfo(const KittiSequence& k) {
  nlohmann::json j = {{"layout", "kitti"}};
  const auto scans = filesWith(k.velodyne_dir, {".bin"});
  std::cout << k.root << ": KITTI sequence\n";
  std::vector<Timestamp> times;
  if (!k.times_file.empty()) times = readKittiTimes(k.times_file);
  j["scans"] = stampsJson(times);
  j["scans"]["files"] = scans.size();
  std::cout << "  velodyne/  " << scans.size() << " scans";
  if (!scans.empty()) std::cout << "; " << scanFields(scans.front());
  std::cout << "\n  times.txt  " << (k.times_file.empty() ? "MISSING (the folder source needs it for the stamps)" : stampsText(j["scans"]) + " times")
            << (times.empty() || times.size() == scans.size() ? "" : "  (differs from the scans: the folder source refuses it)") << "\n";
  if (!k.poses_file.empty()) {
    std::ifstream in(k.poses_file);
    std::size_t n = 0;
    for (std::string line; std::getline(in, line);) n += line.find_first_not_of(" \t\r") != std::string::npos;
    j["poses"] = n;
    std::cout << "  poses.txt  " << n << " poses (KITTI: the left camera's)\n";
  }
  if (!k.calib_file.empty()) {
    const bool tr = readKittiVeloToCam(k.calib_file).has_value();
    j["calib_tr"] = tr;
    std::cout << "  calib.txt  " << (tr ? "with Tr (velodyne to cam0): trajectory_file turns the camera's poses into the LiDAR's"
                                        : "without Tr: poses are taken as the LiDAR's")
              << "\n";
  }
  for (const auto& d : k.image_dirs) {
    const auto images = filesWith(fs::path(k.root) / d, {".png", ".jpg"});
    j["images"][d] = images.size();
    std::cout << "  " << d << "/  " << images.size() << " images (stamped by their scan's time)\n";
  }
  return j;
}

nlohmann::json plainFolderInfo(const fs::path& root) {
  nlohmann::json j = {{"layout", "folder"}};
  std::cout << root.string() << ": recording folder\n";
  const auto scans = filesWith(root / "lidar", {".pcd", ".ply", ".bin"});
  std::vector<Timestamp> times;
  const fs::path stamps = root / "lidar" / "timestamps.txt";
  if (!fs::exists(stamps))
    for (const auto& f : scans)
      if (const auto t = StampedFiles::parseStamp(f.stem().string())) times.push_back(*t);
  j["scans"] = stampsJson(times);
  j["scans"]["files"] = scans.size();
  std::cout << "  lidar/  " << scans.size() << " scans, stamped by "
            << (fs::exists(stamps) ? "lidar/timestamps.txt" : "their file names (" + stampsText(j["scans"]) + ")");
  if (!scans.empty()) std::cout << "\n      " << scanFields(scans.front());
  std::cout << "\n";
  if (fs::exists(root / "imu.csv")) {
    std::ifstream in((root / "imu.csv").string());
    std::vector<Timestamp> imu;
    for (std::string line; std::getline(in, line);) {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream ls(line);
      std::string first;
      if (ls >> first)
        if (const auto t = StampedFiles::parseStamp(first)) imu.push_back(*t);
    }
    j["imu"] = stampsJson(imu);
    std::cout << "  imu.csv  " << stampsText(j["imu"]) << " samples\n";
  } else {
    std::cout << "  no imu.csv (set lidar_only: true; lio needs one)\n";
  }
  for (fs::directory_iterator it(root), end; it != end; ++it) {
    if (!fs::is_directory(it->path()) || it->path().filename() == "lidar") continue;
    const StampedFiles images(it->path().string(), {".png", ".jpg", ".jpeg"});
    if (images.size() == 0) continue;
    std::vector<Timestamp> t;
    for (const auto& f : images.files()) t.push_back(f.first);
    const std::string name = it->path().filename().string();
    j["cameras"][name] = stampsJson(t);
    std::cout << "  " << name << "/  " << stampsText(j["cameras"][name]) << " images (a camera folder when the calibration names it)\n";
  }
  return j;
}

}  // namespace

nlohmann::json folderInfo(const std::string& folder) {
  if (const auto kitti = KittiSequence::detect(folder); kitti && !fs::is_directory(fs::path(folder) / "lidar")) return kittiInfo(*kitti);
  if (!fs::is_directory(fs::path(folder) / "lidar"))
    throw DataError(folder, "is neither a recording folder (lidar/, imu.csv, camera folders) nor a KITTI sequence (velodyne/, times.txt)");
  return plainFolderInfo(folder);
}

std::vector<Timestamp> folderScanStamps(const std::string& folder) {
  const fs::path root(folder);
  const bool kitti = !fs::is_directory(root / "lidar") && KittiSequence::detect(folder);
  const fs::path dir = root / (kitti ? "velodyne" : "lidar");
  const fs::path stamps = dir / "timestamps.txt";
  std::vector<Timestamp> out;
  if (fs::exists(stamps)) {
    std::ifstream in(stamps.string());
    for (std::string line; std::getline(in, line);)
      if (const auto t = StampedFiles::parseStamp(line.substr(0, line.find_last_not_of(" \t\r") + 1))) out.push_back(*t);
    return out;
  }
  if (kitti) return fs::exists(root / "times.txt") ? readKittiTimes((root / "times.txt").string()) : out;
  for (const auto& f : filesWith(dir, {".pcd", ".ply", ".bin"}))
    if (const auto t = StampedFiles::parseStamp(f.stem().string())) out.push_back(*t);
  return out;
}

}  // namespace semesh::cli
