#include "semesh/calibration.hpp"

#include <algorithm>
#include <cmath>

#include "semesh/errors.hpp"
#include "semesh/params.hpp"
#include "semesh/util/text_match.hpp"
#include "yaml_file.hpp"

namespace semesh {

const char* toString(DistortionModel m) {
  switch (m) {
    case DistortionModel::None: return "none";
    case DistortionModel::RadTan: return "radtan";
    case DistortionModel::Equidistant: return "equidistant";
  }
  return "?";
}

std::size_t Calibration::cameraForTopic(const std::string& topic, std::size_t position) const {
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const std::string& ct = cameras[c].topic;
    if (!ct.empty() && (topic == ct || topic == ct + "/compressed")) return c;
  }
  return position;
}

int Calibration::findCamera(const std::string& name) const {
  for (std::size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

/// Plausibility bounds for what a calibration file may say (see docs/reliability.md).
constexpr double kMaxSensorOffsetM = 10.0;  ///< |translation| of any extrinsic
constexpr double kMaxTimeShiftS = 1.0;      ///< |timeshift_cam_imu|

struct Reader {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& msg) const {
    throw ConfigError(locationOf(at, file), "'" + key + "': " + msg);
  }

  YAML::Node need(const YAML::Node& parent, const std::string& parent_key, const std::string& key) const {
    const YAML::Node n = parent[key];
    if (!n) fail(parent, parent_key, "missing key '" + key + "'");
    return n;
  }

  double number(const YAML::Node& n, const std::string& key) const {
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(n, key, "not a finite number");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, key, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a non-scalar")) + "'");
    }
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(n, key, "expected a list of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) out.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
    return out;
  }

  /// A 4x4 homogeneous transform as 4 rows of 4, or 16 numbers row-major.
  Eigen::Isometry3d transform(const YAML::Node& n, const std::string& key) const {
    std::vector<double> v;
    if (n.IsSequence() && n.size() == 4 && n[0].IsSequence()) {
      for (std::size_t r = 0; r < 4; ++r) {
        const auto row = numbers(n[r], key + "[" + std::to_string(r) + "]");
        if (row.size() != 4) fail(n[r], key, "row " + std::to_string(r) + " has " + std::to_string(row.size()) + " numbers, expected 4");
        v.insert(v.end(), row.begin(), row.end());
      }
    } else {
      v = numbers(n, key);
      if (v.size() != 16) fail(n, key, "expected a 4x4 matrix (4 rows of 4 or 16 numbers), got " + std::to_string(v.size()) + " numbers");
    }
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
    const double bottom = std::abs(m(3, 0)) + std::abs(m(3, 1)) + std::abs(m(3, 2)) + std::abs(m(3, 3) - 1.0);
    if (bottom > 1e-9) fail(n, key, "the last row must be [0, 0, 0, 1]");
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (err > kRotationTolerance)
      fail(n, key, "rotation is not orthonormal (max |R^T R - I| = " + std::to_string(err) + " > " +
                       std::to_string(kRotationTolerance) + ")");
    if (R.determinant() < 0) fail(n, key, "rotation has determinant -1 (a reflection, not a rotation)");
    // Re-project onto SO(3) so downstream products stay exactly rigid.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = svd.matrixU() * svd.matrixV().transpose();
    T.translation() = m.topRightCorner<3, 1>();
    // Sensors of one rig sit within a few metres of each other; a larger offset is a
    // unit mistake (mm for m) or a broken file, and would put the geometry far away.
    if (!(T.translation().norm() <= kMaxSensorOffsetM))
      fail(n, key, "translation of " + std::to_string(T.translation().norm()) + " m is implausible for sensors on one rig (at most " +
                       std::to_string(static_cast<int>(kMaxSensorOffsetM)) + " m; millimetres given as metres?)");
    return T;
  }
};

DistortionModel parseModel(const Reader& rd, const YAML::Node& n, const std::string& key) {
  const std::string s = n.as<std::string>("");
  if (s == "radtan" || s == "plumb_bob" || s == "radial-tangential") return DistortionModel::RadTan;
  if (s == "equidistant" || s == "equi" || s == "fisheye") return DistortionModel::Equidistant;
  if (s == "none") return DistortionModel::None;
  const std::vector<std::string> known{"radtan", "equidistant", "none"};
  rd.fail(n, key, "unknown distortion model '" + s + "'" + didYouMean(s, known) + "; known: " + joinNames(known));
}

CameraCalibration readCamera(const Reader& rd, const std::string& name, const YAML::Node& cam) {
  CameraCalibration c;
  c.name = name;
  if (!cam.IsMap()) rd.fail(cam, name, "expected a mapping with T_cam_imu, intrinsics, ...");
  const std::string model = cam["camera_model"] ? cam["camera_model"].as<std::string>("") : "pinhole";
  if (model != "pinhole")
    rd.fail(cam["camera_model"], name + ".camera_model", "camera model '" + model + "' is not supported (only pinhole)");
  const auto intr = rd.numbers(rd.need(cam, name, "intrinsics"), name + ".intrinsics");
  if (intr.size() != 4) rd.fail(cam["intrinsics"], name + ".intrinsics", "expected [fu, fv, pu, pv]");
  c.intrinsics.fx = intr[0];
  c.intrinsics.fy = intr[1];
  c.intrinsics.cx = intr[2];
  c.intrinsics.cy = intr[3];
  if (!(c.intrinsics.fx > 0) || !(c.intrinsics.fy > 0))
    rd.fail(cam["intrinsics"], name + ".intrinsics", "focal lengths must be positive");
  const auto res = rd.numbers(rd.need(cam, name, "resolution"), name + ".resolution");
  if (res.size() != 2 || !(res[0] >= 1 && res[0] <= 100000) || !(res[1] >= 1 && res[1] <= 100000) || res[0] != std::floor(res[0]) ||
      res[1] != std::floor(res[1]))
    rd.fail(cam["resolution"], name + ".resolution", "expected [width, height] in whole pixels (1 .. 100000)");
  c.intrinsics.width = static_cast<int>(res[0]);
  c.intrinsics.height = static_cast<int>(res[1]);
  // A principal point outside the image projects nothing where the image is: every point
  // would be unlabelled without a word (swapped pu/pv, or intrinsics of another resolution).
  if (!(c.intrinsics.cx >= 0 && c.intrinsics.cx <= res[0] && c.intrinsics.cy >= 0 && c.intrinsics.cy <= res[1]))
    rd.fail(cam["intrinsics"], name + ".intrinsics",
            "principal point (" + std::to_string(c.intrinsics.cx) + ", " + std::to_string(c.intrinsics.cy) + ") lies outside the " +
                std::to_string(c.intrinsics.width) + " x " + std::to_string(c.intrinsics.height) + " image");
  const YAML::Node dm = cam["distortion_model"];
  c.intrinsics.model = dm ? parseModel(rd, dm, name + ".distortion_model") : DistortionModel::None;
  if (cam["distortion_coeffs"]) c.intrinsics.coeffs = rd.numbers(cam["distortion_coeffs"], name + ".distortion_coeffs");
  const std::size_t n = c.intrinsics.coeffs.size();
  const bool ok = (c.intrinsics.model == DistortionModel::None && (n == 0 || std::all_of(c.intrinsics.coeffs.begin(), c.intrinsics.coeffs.end(), [](double v) { return v == 0; }))) ||
                  (c.intrinsics.model == DistortionModel::RadTan && (n == 4 || n == 5)) ||
                  (c.intrinsics.model == DistortionModel::Equidistant && n == 4);
  if (!ok)
    rd.fail(cam["distortion_coeffs"] ? cam["distortion_coeffs"] : cam, name + ".distortion_coeffs",
            std::to_string(n) + " coefficients do not fit the " + toString(c.intrinsics.model) +
                " model (radtan: k1 k2 p1 p2 [k3]; equidistant: k1 k2 k3 k4)");
  c.T_C_I = rd.transform(rd.need(cam, name, "T_cam_imu"), name + ".T_cam_imu");
  if (cam["timeshift_cam_imu"]) {
    c.time_shift_s = rd.number(cam["timeshift_cam_imu"], name + ".timeshift_cam_imu");
    if (!(std::abs(c.time_shift_s) <= kMaxTimeShiftS))
      rd.fail(cam["timeshift_cam_imu"], name + ".timeshift_cam_imu",
              std::to_string(c.time_shift_s) + " s is implausible (at most 1 s; Kalibr gives seconds, not ms or ns)");
  }
  if (cam["rostopic"]) c.topic = cam["rostopic"].as<std::string>("");
  return c;
}

}  // namespace

std::vector<CameraCalibration> loadKalibrCamchain(const std::string& path) {
  const YAML::Node root = detail::loadYamlFile(path);
  Reader rd{path};
  if (!root.IsMap()) throw ConfigError(SourceLocation{path, 1, 1, ""}, "a camchain must map cam0, cam1, ... to cameras");
  std::vector<CameraCalibration> cams;
  // Kalibr names cameras cam0..camN; take them in numeric order and refuse gaps.
  for (int i = 0;; ++i) {
    const std::string name = "cam" + std::to_string(i);
    const YAML::Node cam = root[name];
    if (!cam) break;
    cams.push_back(readCamera(rd, name, cam));
  }
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>("");
    bool known = false;
    for (const auto& c : cams) known = known || c.name == key;
    if (!known)
      throw ConfigError(locationOf(kv.first, path), "'" + key + "': unexpected key (cameras must be named cam0, cam1, ... without gaps)");
  }
  if (cams.empty()) throw ConfigError(SourceLocation{path, 1, 1, ""}, "no cameras (expected cam0, cam1, ...)");
  return cams;
}

Eigen::Isometry3d loadLidarImuExtrinsic(const std::string& path) {
  const YAML::Node root = detail::loadYamlFile(path);
  Reader rd{path};
  if (!root.IsMap() || !root["T_imu_lidar"])
    throw ConfigError(SourceLocation{path, 1, 1, ""}, "missing key 'T_imu_lidar' (a 4x4 LiDAR-to-IMU transform)");
  return rd.transform(root["T_imu_lidar"], "T_imu_lidar");
}

Calibration loadCalibration(const std::string& camchain_path, const std::string& lidar_imu_path) {
  Calibration c;
  c.camchain_file = camchain_path;
  c.lidar_imu_file = lidar_imu_path;
  if (!camchain_path.empty()) c.cameras = loadKalibrCamchain(camchain_path);
  if (!lidar_imu_path.empty()) {
    c.T_I_L = loadLidarImuExtrinsic(lidar_imu_path);
    c.has_lidar_imu = true;
  }
  return c;
}

}  // namespace semesh
