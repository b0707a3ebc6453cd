#include "semesh/util/kitti_sequence.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/SVD>
#include <boost/filesystem.hpp>

#include "semesh/errors.hpp"

namespace semesh {

namespace fs = boost::filesystem;

std::optional<KittiSequence> KittiSequence::detect(const std::string& folder) {
  const fs::path root(folder);
  if (!fs::is_directory(root / "velodyne")) return std::nullopt;
  KittiSequence s;
  s.root = root.string();
  s.velodyne_dir = (root / "velodyne").string();
  auto file = [&](const char* name) { return fs::is_regular_file(root / name) ? (root / name).string() : std::string(); };
  s.times_file = file("times.txt");
  s.calib_file = file("calib.txt");
  s.poses_file = file("poses.txt");
  for (const char* dir : {"image_0", "image_1", "image_2", "image_3"})
    if (fs::is_directory(root / dir)) s.image_dirs.emplace_back(dir);
  return s;
}

std::string kittiFileBeside(const std::string& poses_path, const std::string& name) {
  const fs::path beside = fs::path(poses_path).parent_path() / name;
  return fs::is_regular_file(beside) ? beside.string() : std::string();
}

Eigen::Isometry3d kittiRigid(const Eigen::Matrix<double, 3, 4>& m, const std::string& where) {
  const Eigen::Matrix3d R = m.leftCols<3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 || R.determinant() < 0)
    throw DataError(where, "rotation is not orthonormal");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = m.col(3);
  return T;
}

std::vector<Timestamp> readKittiTimes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, "cannot open the times file");
  std::vector<Timestamp> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    double seconds = 0;
    std::string rest;
    if (!(ls >> seconds) || (ls >> rest) || !std::isfinite(seconds) || seconds < 0)
      throw DataError(path + ":" + std::to_string(n), "expected one time in seconds, found '" + line + "'");
    if (!out.empty() && fromSeconds(seconds) <= out.back())
      throw DataError(path + ":" + std::to_string(n), "times must increase");
    out.push_back(fromSeconds(seconds));
  }
  if (out.empty()) throw DataError(path, "no times in the file");
  return out;
}

std::optional<Eigen::Isometry3d> readKittiVeloToCam(const std::string& calib_path) {
  std::ifstream in(calib_path);
  if (!in) throw DataError(calib_path, "cannot open the calibration file");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    if (key != "Tr" && key != "Tr_velo_to_cam") continue;
    std::istringstream ls(line.substr(colon + 1));
    Eigen::Matrix<double, 3, 4> m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (!(ls >> m(r, c))) throw DataError(calib_path + ":" + std::to_string(n), key + " needs 12 numbers (a 3x4 matrix, row-major)");
    return kittiRigid(m, calib_path + ":" + std::to_string(n));
  }
  return std::nullopt;
}

}  // namespace semesh
