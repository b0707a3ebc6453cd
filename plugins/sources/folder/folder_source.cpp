// DataSource `folder`: a recording stored as plain files (see docs/formats.md):
//   DIR/lidar/*.pcd|*.ply|*.bin   scans (KITTI .bin = float32 x y z intensity)
//   DIR/lidar/timestamps.txt      one stamp per scan in file-name order (else stems are stamps)
//   DIR/imu.csv                   stamp, gx, gy, gz, ax, ay, az
//   DIR/<camera>/<stamp>.png|jpg  images, one folder per calibrated camera
// or a KITTI sequence as distributed (velodyne/, times.txt, image_2/: util/kitti_sequence.hpp).
#include <algorithm>
#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include "semesh/log.hpp"
#include "semesh/plugin.hpp"
#include "semesh/util/image_codec.hpp"
#include "semesh/util/kitti_sequence.hpp"
#include "semesh/util/pcd_check.hpp"
#include "semesh/util/point_fields.hpp"
#include "semesh/util/stamped_files.hpp"

namespace {

using namespace semesh;
namespace fs = boost::filesystem;

struct Item {
  Timestamp stamp;
  int kind;  // 0 imu, 1 scan, 2 frame
  std::size_t index;
  int camera;
};

class FolderSource : public DataSource {
 public:
  explicit FolderSource(const StageInit& init) : decode_(decodeOptionsFrom(init.params)) {
    const ParamSet& p = init.params;
    root_ = p.getPath("path");
    if (!fs::is_directory(root_)) throw p.error("path", "'" + root_ + "' is not a folder");
    // A KITTI sequence folder (velodyne/, times.txt) is read as it is distributed.
    if (!p.isGiven("lidar_folder") && !fs::is_directory(fs::path(root_) / "lidar")) kitti_ = KittiSequence::detect(root_);
    if (kitti_) {
      if (!p.isGiven("point_time")) decode_.fallback = PointTime::None;  // KITTI's scans are motion-compensated already
      indexKittiScans(p);
    } else {
      indexScans(p);
    }
    const fs::path imu = fs::path(root_) / p.getString("imu_file");
    streams_.imu = fs::exists(imu);
    if (fs::exists(imu)) readImu(imu.string());
    else if (!p.getBool("lidar_only") && !kitti_)
      throw p.error("imu_file", "no IMU file '" + imu.string() + "'; set lidar_only: true to run without one");
    std::vector<std::string> cams = p.getStringList("cameras");
    if (!p.isGiven("cameras"))
      for (std::size_t i = 0; i < init.calibration.cameras.size(); ++i) {
        const std::string folder = cameraFolder(init.calibration.cameras[i].name, i);
        if (!folder.empty()) cams.push_back(folder);
      }
    streams_.cameras = cams.size();
    for (std::size_t i = 0; i < cams.size(); ++i) {
      const fs::path dir = fs::path(root_) / cams[i];
      if (!fs::is_directory(dir)) throw p.error("cameras", "no camera folder '" + dir.string() + "'");
      int index = init.calibration.findCamera(cams[i]);
      if (index < 0) index = static_cast<int>(i);
      if (kitti_) {
        indexKittiImages(dir, index);
        continue;
      }
      StampedFiles files(dir.string(), {".png", ".jpg", ".jpeg"});
      for (const auto& f : files.files()) {
        items_.push_back({f.first, 2, images_.size(), index});
        images_.push_back(f.second);
      }
    }
    std::stable_sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) { return a.stamp < b.stamp; });
    if (kitti_) {
      std::string cameras;
      for (const auto& c : cams) cameras += (cameras.empty() ? "" : ", ") + c;
      logInfo("folder: " + root_ + " is a KITTI sequence: " + std::to_string(scans_.size()) + " scans from velodyne/ stamped by " +
              (fs::exists(fs::path(kitti_->velodyne_dir) / "timestamps.txt") ? "velodyne/timestamps.txt" : "times.txt") +
              (decode_.fallback == PointTime::None ? ", no per-point times (KITTI's scans are motion-compensated)" : "") +
              (streams_.imu ? "" : ", no IMU") + (cameras.empty() ? ", no camera folder matched" : ", cameras from " + cameras));
    }
  }

  bool next(SensorEvent& e) override {
    if (pos_ >= items_.size()) return false;
    const Item& it = items_[pos_++];
    if (it.kind == 0) {
      e = imu_[it.index];
    } else if (it.kind == 1) {
      LidarScan scan = readScan(scans_[it.index], it.stamp);
      e = std::move(scan);
    } else {
      CameraFrame f;
      f.stamp = it.stamp;
      f.camera_index = it.camera;
      if (imagePixelsNeeded()) {  // else the file's stamp and camera are all a stage reads
        f.image = readImageFile(images_[it.index], ImageChannels::Color);
      }
      e = std::move(f);
    }
    return true;
  }

  std::optional<std::size_t> expectedScans() const override { return scans_.size(); }
  Streams streams() const override { return streams_; }

  void finish() override {
    if (report_) reportDecodeStats(*report_, stats_);
  }

 private:
  std::vector<fs::path> scanFiles(const ParamSet& p, const fs::path& dir) const {
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir), end; it != end; ++it) {
      const std::string ext = it->path().extension().string();
      if (ext == ".pcd" || ext == ".ply" || ext == ".bin") files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw p.error("lidar_folder", "no .pcd, .ply or .bin scans in '" + dir.string() + "'");
    return files;
  }

  void indexScans(const ParamSet& p) {
    const fs::path dir = fs::path(root_) / p.getString("lidar_folder");
    if (!fs::is_directory(dir))
      throw p.error("lidar_folder", "no scan folder '" + dir.string() + "' (nor a KITTI sequence's velodyne/ beside it)");
    indexScans(p, dir);
  }

  /// Scans in `dir`, stamped by dir/timestamps.txt or by their file names.
  void indexScans(const ParamSet& p, const fs::path& dir) {
    const std::vector<fs::path> files = scanFiles(p, dir);
    const fs::path stamps = dir / "timestamps.txt";
    std::vector<Timestamp> times;
    if (fs::exists(stamps)) {
      std::ifstream in(stamps.string());
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        line.erase(0, line.find_first_not_of(" \t"));
        line.erase(line.find_last_not_of(" \t\r") + 1);
        if (line.empty() || line[0] == '#') continue;
        const auto t = StampedFiles::parseStamp(line);
        if (!t) throw DataError(stamps.string() + ":" + std::to_string(n), "not a stamp (ns integer or decimal seconds): '" + line + "'");
        times.push_back(*t);
      }
      if (times.size() != files.size())
        throw DataError(stamps.string(), std::to_string(times.size()) + " stamps for " + std::to_string(files.size()) + " scans in " + dir.string());
    } else {
      for (const auto& f : files) {
        const auto t = StampedFiles::parseStamp(f.stem().string());
        if (!t) throw DataError(f.string(), "scan file names must be stamps when there is no lidar/timestamps.txt");
        times.push_back(*t);
      }
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
      items_.push_back({times[i], 1, scans_.size(), 0});
      scans_.push_back(files[i].string());
    }
  }

  /// velodyne/*.bin stamped by times.txt (one line per scan, in file-name order).
  void indexKittiScans(const ParamSet& p) {
    const fs::path dir(kitti_->velodyne_dir);
    if (fs::exists(dir / "timestamps.txt")) return indexScans(p, dir);
    if (kitti_->times_file.empty())
      throw p.error("path", "'" + root_ + "' has velodyne/ but no times.txt: a KITTI sequence stamps its scans there");
    std::vector<fs::path> files = scanFiles(p, dir);
    kitti_times_ = readKittiTimes(kitti_->times_file);
    if (kitti_times_.size() != files.size())
      throw DataError(kitti_->times_file, std::to_string(kitti_times_.size()) + " times for " + std::to_string(files.size()) + " scans in " + dir.string());
    for (std::size_t i = 0; i < files.size(); ++i) {
      items_.push_back({kitti_times_[i], 1, scans_.size(), 0});
      scans_.push_back(files[i].string());
    }
  }

  /// KITTI names images by scan index (000042.png): their stamps are the scans'.
  void indexKittiImages(const fs::path& dir, int camera) {
    std::vector<Timestamp> times = kitti_times_;
    if (times.empty() && !kitti_->times_file.empty()) times = readKittiTimes(kitti_->times_file);
    for (fs::directory_iterator it(dir), end; it != end; ++it) {
      const std::string ext = it->path().extension().string();
      if (ext != ".png" && ext != ".jpg") continue;
      const std::string stem = it->path().stem().string();
      if (stem.empty() || stem.find_first_not_of("0123456789") != std::string::npos) continue;
      const std::size_t k = std::stoul(stem);
      if (k >= times.size())
        throw DataError(it->path().string(), "image index " + stem + " is past the " + std::to_string(times.size()) + " times of " + kitti_->times_file);
      items_.push_back({times[k], 2, images_.size(), camera});
      images_.push_back(it->path().string());
    }
  }

  /// The folder holding a calibrated camera's images: its own name, or in a KITTI
  /// sequence image_2 / image_3 for the first two cameras (the calibration converter's
  /// cam0 = image_2, cam1 = image_3). Empty when there is none.
  std::string cameraFolder(const std::string& name, std::size_t index) const {
    if (fs::is_directory(fs::path(root_) / name)) return name;
    if (kitti_ && index < 2) {
      const std::string kitti_name = "image_" + std::to_string(2 + index);
      if (fs::is_directory(fs::path(root_) / kitti_name)) return kitti_name;
    }
    return {};
  }

  void readImu(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#') continue;
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream ls(line);
      std::string stamp_text;
      double v[6];
      ls >> stamp_text;
      const auto t = StampedFiles::parseStamp(stamp_text);
      bool ok = t.has_value();
      for (double& x : v) ok = ok && static_cast<bool>(ls >> x) && std::isfinite(x);
      if (!ok) {
        if (n == 1) continue;  // a header line
        throw DataError(path + ":" + std::to_string(n), "expected: stamp, gx, gy, gz, ax, ay, az");
      }
      ImuSample s;
      s.stamp = *t;
      s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
      s.accel = Eigen::Vector3d(v[3], v[4], v[5]);
      items_.push_back({s.stamp, 0, imu_.size(), 0});
      imu_.push_back(s);
    }
  }

  LidarScan readScan(const std::string& file, Timestamp stamp) {
    pcl::PCLPointCloud2 cloud;
    std::vector<std::uint8_t> raw;
    PointCloud2View view;
    view.topic = file;
    view.stamp = stamp;
    const std::string ext = fs::path(file).extension().string();
    if (ext == ".bin") {
      std::ifstream in(file, std::ios::binary);
      raw.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (raw.size() % 16 != 0) throw DataError(file, "a KITTI .bin holds float32 x y z intensity records (16 bytes); this one has " + std::to_string(raw.size()) + " bytes");
      view.width = static_cast<std::uint32_t>(raw.size() / 16);
      view.height = 1;
      view.point_step = 16;
      view.row_step = static_cast<std::uint32_t>(raw.size());
      view.fields = {{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}, {"z", 8, FLOAT32, 1}, {"intensity", 12, FLOAT32, 1}};
      view.data = raw.data();
      view.size = raw.size();
    } else {
      if (ext == ".pcd") {
        loadPcdChecked(file, cloud);
      } else {
        int rc = -1;
        try {
          rc = pcl::io::loadPLYFile(file, cloud);
        } catch (const std::exception& e) {
          throw DataError(file, std::string("cannot read the scan: ") + e.what());
        }
        if (rc < 0) throw DataError(file, "cannot read the scan (not a valid ply file)");
      }
      view.width = cloud.width;
      view.height = cloud.height;
      view.point_step = cloud.point_step;
      view.row_step = cloud.row_step;
      view.is_bigendian = cloud.is_bigendian;
      for (const auto& f : cloud.fields) view.fields.push_back({f.name, f.offset, f.datatype, f.count});
      view.data = cloud.data.data();
      view.size = cloud.data.size();
    }
    return decodePointCloud2(view, decode_, stats_);
  }

  std::string root_;
  std::optional<KittiSequence> kitti_;
  std::vector<Timestamp> kitti_times_;
  DecodeOptions decode_;
  DecodeStats stats_;
  std::vector<Item> items_;
  std::vector<std::string> scans_, images_;
  std::vector<ImuSample> imu_;
  Streams streams_;
  std::size_t pos_ = 0;
};

std::vector<ParamSpec> schema() {
  std::vector<ParamSpec> s{
      ParamSpec::path("path", "", "the recording folder").mandatory(),
      ParamSpec::text("lidar_folder", "lidar", "sub-folder with the scans (.pcd, .ply, KITTI .bin)"),
      ParamSpec::text("imu_file", "imu.csv", "IMU file inside the folder: stamp, gx, gy, gz, ax, ay, az"),
      ParamSpec::textList("cameras", {}, "camera sub-folders (default: those named like calibrated cameras)"),
      ParamSpec::boolean("lidar_only", false, "allow a recording without an IMU file")};
  for (auto& p : pointDecodingParams()) s.push_back(p);
  return s;
}

}  // namespace

SEMESH_PLUGIN(FolderSource, "folder", semesh::StageKind::DataSource,
              "a recording as plain files: PCD/PLY/KITTI scans, imu.csv, stamped images", schema)
