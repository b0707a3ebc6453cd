#include "semesh/util/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "semesh/errors.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/kitti_sequence.hpp"

namespace semesh {

namespace {

bool contentLine(std::string& line) {
  const auto hash = line.find('#');
  if (hash != std::string::npos) line.resize(hash);
  return line.find_first_not_of(" \t\r") != std::string::npos;
}

/// Calls `fn(line, number)` for each line of `path` that has content once '#' comments
/// are cut; `fn` returns false to stop.
template <typename Fn>
void forEachContentLine(const std::string& path, Fn&& fn) {
  std::ifstream in(path);
  if (!in) throw DataError(path, "cannot open the trajectory file");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (contentLine(line) && !fn(line, n)) return;
  }
}

void checkIncreasing(const std::vector<StampedPose>& poses, const std::string& path, int line) {
  if (poses.size() >= 2 && poses.back().stamp <= poses[poses.size() - 2].stamp)
    throw DataError(path + ":" + std::to_string(line), "time stamps must increase");
}

}  // namespace

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  std::vector<StampedPose> out;
  forEachContentLine(path, [&](const std::string& line, int n) {
    std::istringstream ls(line);
    double v[8];
    for (double& x : v)
      if (!(ls >> x)) throw DataError(path + ":" + std::to_string(n), "a TUM line has 8 numbers: t tx ty tz qx qy qz qw");
    for (double x : v)
      if (!std::isfinite(x)) throw DataError(path + ":" + std::to_string(n), "non-finite number");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) throw DataError(path + ":" + std::to_string(n), "quaternion is not unit length (|q| = " + std::to_string(q.norm()) + ")");
    StampedPose p;
    p.stamp = fromSeconds(v[0]);
    p.T_W_I.linear() = q.normalized().toRotationMatrix();
    p.T_W_I.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(p);
    checkIncreasing(out, path, n);
    return true;
  });
  if (out.empty()) throw DataError(path, "no poses in the file");
  return out;
}

TrajectoryFormat detectTrajectoryFormat(const std::string& path) {
  std::optional<TrajectoryFormat> format;
  forEachContentLine(path, [&](const std::string& line, int n) {
    std::istringstream ls(line);
    int fields = 0;
    for (std::string word; ls >> word;) ++fields;
    if (fields == 8) format = TrajectoryFormat::Tum;
    else if (fields == 12) format = TrajectoryFormat::Kitti;
    else
      throw DataError(path + ":" + std::to_string(n), "a pose line has " + std::to_string(fields) +
                                                          " fields: TUM has 8 (t tx ty tz qx qy qz qw), KITTI 12 (a 3x4 matrix, row-major)");
    return false;  // the first pose line decides
  });
  if (!format) throw DataError(path, "no poses in the file");
  return *format;
}

std::vector<StampedPose> readTrajectory(const std::string& path, TrajectoryFormat format, const std::string& times_path,
                                        const std::string& times_option) {
  if (format == TrajectoryFormat::Auto) format = detectTrajectoryFormat(path);
  if (format == TrajectoryFormat::Tum) return readTumTrajectory(path);
  if (times_path.empty())
    throw DataError(path, "holds KITTI poses, which carry no time stamps: give " + times_option + " (KITTI's times.txt, a time in seconds a line)");
  return readKittiTrajectory(path, times_path);
}

std::vector<StampedPose> readKittiTrajectory(const std::string& path, const std::string& times_path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, "cannot open the trajectory file");
  if (times_path.empty()) throw DataError(path, "holds KITTI poses, which carry no time stamps: a times file (KITTI's times.txt) is needed");
  const std::vector<Timestamp> times = readKittiTimes(times_path);
  std::vector<StampedPose> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!contentLine(line)) continue;
    std::istringstream ls(line);
    Eigen::Matrix<double, 3, 4> m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (!(ls >> m(r, c))) throw DataError(path + ":" + std::to_string(n), "a KITTI pose line has 12 numbers");
    if (out.size() >= times.size())
      throw DataError(times_path, "has " + std::to_string(times.size()) + " times, fewer than " + path + " has poses");
    StampedPose p;
    p.stamp = times[out.size()];
    p.T_W_I = kittiRigid(m, path + ":" + std::to_string(n));
    out.push_back(p);
    checkIncreasing(out, path, n);
  }
  if (out.empty()) throw DataError(path, "no poses in the file");
  return out;
}

void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  AtomicFile file(path, false);
  std::ostream& out = file.stream();
  out << "# timestamp_s tx ty tz qx qy qz qw\n" << std::fixed;
  for (const auto& p : poses) {
    const Eigen::Quaterniond q(p.T_W_I.linear());
    const Eigen::Vector3d t = p.T_W_I.translation();
    out << std::setprecision(9) << toSeconds(p.stamp) << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' '
        << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  file.commit();
}

Eigen::Isometry3d interpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  out.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return out;
}

PoseTrack::PoseTrack(std::vector<StampedPose> poses) : poses_(std::move(poses)) {
  std::sort(poses_.begin(), poses_.end(), [](const StampedPose& x, const StampedPose& y) { return x.stamp < y.stamp; });
}

std::optional<Eigen::Isometry3d> PoseTrack::at(Timestamp t) const {
  if (poses_.empty() || t < poses_.front().stamp || t > poses_.back().stamp) return std::nullopt;
  auto hi = std::lower_bound(poses_.begin(), poses_.end(), t, [](const StampedPose& p, Timestamp x) { return p.stamp < x; });
  if (hi->stamp == t) return hi->T_W_I;
  const auto lo = hi - 1;
  const double s = static_cast<double>(t - lo->stamp) / static_cast<double>(hi->stamp - lo->stamp);
  return interpolatePose(lo->T_W_I, hi->T_W_I, s);
}

}  // namespace semesh
