// Calibration reading: the project's Kalibr camchains for NTU VIRAL and Oxford Spires must
// reproduce the real published calibration files they were converted from, read here by
// independent readers (OpenCV's FileStorage for the OpenCV-YAML files, yaml-cpp for the
// plain ones), a converted KITTI calibration must project as KITTI's own matrices do, and
// every malformed input must be named with its key and line.
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "semesh/calibration.hpp"
#include "semesh/camera_model.hpp"
#include "semesh/errors.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::sharedData;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

const std::string kConfigs = std::string(SEMESH_SOURCE_DIR) + "/configs/";

Eigen::Matrix4d cvToEigen(const cv::Mat& m) {
  Eigen::Matrix4d e;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e(r, c) = m.at<double>(r, c);
  return e;
}

Eigen::Matrix4d fromTxyzQxyzw(const std::vector<double>& v) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

std::string errorOf(const std::string& yaml) {
  static TempDir dir;
  static int n = 0;
  const std::string f = dir.file("camchain" + std::to_string(n++) + ".yaml");
  writeFile(f, yaml);
  try {
    loadKalibrCamchain(f);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kGoodCam =
    "cam0:\n"
    "  T_cam_imu:\n"
    "  - [1, 0, 0, 0.1]\n"
    "  - [0, 1, 0, 0]\n"
    "  - [0, 0, 1, 0]\n"
    "  - [0, 0, 0, 1]\n"
    "  intrinsics: [400, 400, 320, 240]\n"
    "  distortion_model: radtan\n"
    "  distortion_coeffs: [0.1, -0.01, 0.001, 0.0]\n"
    "  resolution: [640, 480]\n"
    "  timeshift_cam_imu: 0.002\n"
    "  rostopic: /cam0/image_raw\n";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST(Calibration, NtuViralCamchainMatchesTheRealVinsFusionFiles) {
  const auto cams = loadKalibrCamchain(kConfigs + "ntu_viral/camchain.yaml");
  ASSERT_EQ(cams.size(), 2u);
  const char* cam_files[2] = {"ntu-viral-calib/vins_fusion_ntuviral/camLeft.yaml",
                              "ntu-viral-calib/vins_fusion_ntuviral/camRight.yaml"};
  const char* body_keys[2] = {"body_T_cam1", "body_T_cam0"};  // VINS: cam0 = right, cam1 = left
  cv::FileStorage imu_cfg(sharedData("ntu-viral-calib/vins_fusion_ntuviral/viral_stereo_imu_config.yaml"), cv::FileStorage::READ);
  ASSERT_TRUE(imu_cfg.isOpened());
  for (int i = 0; i < 2; ++i) {
    cv::FileStorage fs(sharedData(cam_files[i]), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << cam_files[i];
    const auto& c = cams[static_cast<std::size_t>(i)];
    EXPECT_EQ(c.intrinsics.width, static_cast<int>(fs["image_width"]));
    EXPECT_EQ(c.intrinsics.height, static_cast<int>(fs["image_height"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.fx, static_cast<double>(fs["projection_parameters"]["fx"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.fy, static_cast<double>(fs["projection_parameters"]["fy"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.cx, static_cast<double>(fs["projection_parameters"]["cx"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.cy, static_cast<double>(fs["projection_parameters"]["cy"]));
    EXPECT_EQ(c.intrinsics.model, DistortionModel::RadTan);
    ASSERT_EQ(c.intrinsics.coeffs.size(), 4u);
    EXPECT_DOUBLE_EQ(c.intrinsics.coeffs[0], static_cast<double>(fs["distortion_parameters"]["k1"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.coeffs[1], static_cast<double>(fs["distortion_parameters"]["k2"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.coeffs[2], static_cast<double>(fs["distortion_parameters"]["p1"]));
    EXPECT_DOUBLE_EQ(c.intrinsics.coeffs[3], static_cast<double>(fs["distortion_parameters"]["p2"]));
    cv::Mat body_T_cam;
    imu_cfg[body_keys[i]] >> body_T_cam;
    ASSERT_EQ(body_T_cam.rows, 4);
    // T_cam_imu * body_T_cam must be the identity (up to the 8 printed digits' rigidity).
    const Eigen::Matrix4d product = c.T_C_I.matrix() * cvToEigen(body_T_cam);
    EXPECT_LT((product - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-7) << c.name << "\n" << product;
  }
  EXPECT_EQ(cams[0].topic, "/left/image_raw");
  const Eigen::Isometry3d T_I_L = loadLidarImuExtrinsic(kConfigs + "ntu_viral/lidar_imu.yaml");
  EXPECT_NEAR(T_I_L.translation().x(), -0.050, 1e-12);
  EXPECT_NEAR(T_I_L.translation().z(), 0.055, 1e-12);
}

TEST(Calibration, OxfordSpiresCamchainMatchesTheRealSensorFile) {
  const auto cams = loadKalibrCamchain(kConfigs + "oxford_spires/camchain.yaml");
  ASSERT_EQ(cams.size(), 3u);
  const YAML::Node sensor = YAML::LoadFile(sharedData("oxford-spires-calib/sensor.yaml"))["sensor"];
  const Eigen::Isometry3d T_I_L = loadLidarImuExtrinsic(kConfigs + "oxford_spires/lidar_imu.yaml");
  for (std::size_t i = 0; i < 3; ++i) {
    const YAML::Node cam = sensor["cameras"][i];
    const auto intr = cam["intrinsics"].as<std::vector<double>>();
    const auto dist = cam["extra_params"].as<std::vector<double>>();
    EXPECT_EQ(cams[i].intrinsics.model, DistortionModel::Equidistant);
    EXPECT_DOUBLE_EQ(cams[i].intrinsics.fx, intr[0]);
    EXPECT_DOUBLE_EQ(cams[i].intrinsics.cy, intr[3]);
    EXPECT_EQ(cams[i].intrinsics.coeffs, dist);
    EXPECT_EQ(cams[i].intrinsics.width, cam["image_width"].as<int>());
    EXPECT_EQ(cams[i].topic, cam["topic"].as<std::string>());
    // Through the chain, each camera's T_cam_lidar must come back exactly as published.
    const Eigen::Matrix4d T_C_L = (cams[i].T_C_I * T_I_L).matrix();
    const Eigen::Matrix4d expected = fromTxyzQxyzw(cam["T_cam_lidar_t_xyz_q_xyzw"].as<std::vector<double>>());
    EXPECT_LT((T_C_L - expected).cwiseAbs().maxCoeff(), 1e-9) << i;
  }
  const Eigen::Matrix4d front_imu = fromTxyzQxyzw(sensor["cameras"][0]["T_cam_imu_t_xyz_q_xyzw"].as<std::vector<double>>());
  EXPECT_LT((cams[0].T_C_I.matrix() - front_imu).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Calibration, ReadsAGoodCameraExactly) {
  EXPECT_EQ(errorOf(kGoodCam), "");
  TempDir d;
  writeFile(d.file("c.yaml"), kGoodCam);
  const auto cams = loadKalibrCamchain(d.file("c.yaml"));
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_DOUBLE_EQ(cams[0].time_shift_s, 0.002);
  EXPECT_DOUBLE_EQ(cams[0].T_C_I.translation().x(), 0.1);
  EXPECT_EQ(cams[0].intrinsics.coeffs.size(), 4u);
}

TEST(Calibration, NonOrthonormalRotationNamesTheKeyAndLine) {
  const std::string e = errorOf(replaced(kGoodCam, "- [0, 1, 0, 0]", "- [0, 1.01, 0, 0]"));
  EXPECT_NE(e.find(":3:3: error: 'cam0.T_cam_imu': rotation is not orthonormal"), std::string::npos) << e;
  const std::string refl = errorOf(replaced(kGoodCam, "- [0, 0, 1, 0]\n", "- [0, 0, -1, 0]\n"));
  EXPECT_NE(refl.find("determinant -1"), std::string::npos) << refl;
}

TEST(Calibration, ChecksFocalLengthsModelsAndCoefficientCounts) {
  EXPECT_NE(errorOf(replaced(kGoodCam, "[400, 400, 320, 240]", "[-400, 400, 320, 240]")).find("'cam0.intrinsics': focal lengths must be positive"), std::string::npos);
  const std::string m = errorOf(replaced(kGoodCam, "radtan", "radtann"));
  EXPECT_NE(m.find(":8:21: error: 'cam0.distortion_model': unknown distortion model 'radtann' (did you mean 'radtan'?)"), std::string::npos) << m;
  EXPECT_NE(errorOf(replaced(kGoodCam, "[0.1, -0.01, 0.001, 0.0]", "[0.1, -0.01]")).find("2 coefficients do not fit the radtan model"), std::string::npos);
  EXPECT_NE(errorOf(replaced(kGoodCam, "  intrinsics: [400, 400, 320, 240]\n", "")).find("'cam0': missing key 'intrinsics'"), std::string::npos);
  EXPECT_NE(errorOf(replaced(kGoodCam, "- [0, 0, 0, 1]", "- [0, 0, 1, 1]")).find("last row must be [0, 0, 0, 1]"), std::string::npos);
  EXPECT_NE(errorOf(replaced(kGoodCam, "[640, 480]", "[640]")).find("'cam0.resolution': expected [width, height]"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kGoodCam) + "cam2: {}\n").find("'cam2': unexpected key"), std::string::npos);
}

TEST(Calibration, MissingAndMalformedFilesAreNamed) {
  TempDir d;
  try {
    loadKalibrCamchain(d.file("absent.yaml"));
    FAIL() << "no error for a missing file";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml: error: cannot open the file"), std::string::npos) << e.what();
  }
  EXPECT_NE(errorOf("cam0: [1, 2\n").find("malformed YAML"), std::string::npos);
  writeFile(d.file("li.yaml"), "T_imu_lidar: [1, 0, 0]\n");
  try {
    loadLidarImuExtrinsic(d.file("li.yaml"));
    FAIL() << "no error for a short matrix";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("li.yaml:1:14: error: 'T_imu_lidar': expected a 4x4 matrix"), std::string::npos) << e.what();
  }
}

TEST(Calibration, ImplausibleIntrinsicsAndExtrinsicsAreRefusedAtLoadTime) {
  // Each of these ran to the end before, with nothing labelled or the geometry far away.
  const std::string outside = errorOf(replaced(kGoodCam, "[400, 400, 320, 240]", "[400, 400, 900, 240]"));
  EXPECT_NE(outside.find("'cam0.intrinsics': principal point (900.000000, 240.000000) lies outside the 640 x 480 image"),
            std::string::npos)
      << outside;
  EXPECT_NE(errorOf(replaced(kGoodCam, "[400, 400, 320, 240]", "[400, 400, 320, -1]")).find("lies outside"), std::string::npos);
  // On the edge is still inside.
  EXPECT_EQ(errorOf(replaced(kGoodCam, "[400, 400, 320, 240]", "[400, 400, 640, 0]")), "");
  const std::string far = errorOf(replaced(kGoodCam, "- [1, 0, 0, 0.1]", "- [1, 0, 0, 125]"));
  EXPECT_NE(far.find("'cam0.T_cam_imu': translation of 125.000000 m is implausible"), std::string::npos) << far;
  const std::string shift = errorOf(replaced(kGoodCam, "timeshift_cam_imu: 0.002", "timeshift_cam_imu: 2000"));
  EXPECT_NE(shift.find("'cam0.timeshift_cam_imu': 2000.000000 s is implausible"), std::string::npos) << shift;

  TempDir d;
  for (const std::string t : {"1e300", "15"}) {
    writeFile(d.file("li.yaml"), "T_imu_lidar: [1, 0, 0, " + t + ", 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
    try {
      loadLidarImuExtrinsic(d.file("li.yaml"));
      ADD_FAILURE() << t << ": no error";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("li.yaml:1:14: error: 'T_imu_lidar': translation of"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("at most 10 m"), std::string::npos) << e.what();
    }
  }
  writeFile(d.file("li.yaml"), "T_imu_lidar: [1, 0, 0, 9.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  EXPECT_NEAR(loadLidarImuExtrinsic(d.file("li.yaml")).translation().x(), 9.5, 1e-12);
}

TEST(Calibration, KittiCalibrationConvertsToProjectionsThatMatchKittisMatrices) {
  // tools/convert_calibration.py kitti on a real KITTI calib.txt; the converted camchain and
  // lidar_imu.yaml, loaded as a run loads them, must project Velodyne points where KITTI's
  // own P2 * R0_rect * Tr_velo_to_cam does.
  const std::string dir = sharedData("kitti-object-3frames/training");
  TempDir d;
  const std::string py = test::pythonWith("numpy");
  const auto r = test::runCommand(py + " '" + SEMESH_SOURCE_DIR + "/tools/convert_calibration.py' kitti " + dir + "/calib/000001.txt " +
                                  d.str() + " " + dir + "/image_2/000001.png");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Calibration calib = loadCalibration(d.file("camchain.yaml"), d.file("lidar_imu.yaml"));
  ASSERT_EQ(calib.cameras.size(), 2u);
  EXPECT_EQ(calib.cameras[0].intrinsics.width, 1242);
  EXPECT_EQ(calib.cameras[0].intrinsics.height, 375);
  // KITTI's matrices, read here directly.
  std::map<std::string, std::vector<double>> m;
  std::ifstream cf(dir + "/calib/000001.txt");
  for (std::string line; std::getline(cf, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream in(line.substr(colon + 1));
    for (double v; in >> v;) m[line.substr(0, colon)].push_back(v);
  }
  Eigen::Matrix4d R0 = Eigen::Matrix4d::Identity(), Tr = Eigen::Matrix4d::Identity();
  Eigen::Matrix<double, 3, 4> P2, P3;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) {
      if (j < 3) R0(i, j) = m["R0_rect"][static_cast<std::size_t>(i * 3 + j)];
      Tr(i, j) = m["Tr_velo_to_cam"][static_cast<std::size_t>(i * 4 + j)];
      P2(i, j) = m["P2"][static_cast<std::size_t>(i * 4 + j)];
      P3(i, j) = m["P3"][static_cast<std::size_t>(i * 4 + j)];
    }
  int compared = 0;
  for (double x = 5; x <= 40; x += 5)
    for (double y = -6; y <= 6; y += 3)
      for (double z = -1.5; z <= 1.5; z += 1.5) {
        const Eigen::Vector4d X(x, y, z, 1);
        for (int cam = 0; cam < 2; ++cam) {
          const Eigen::Vector3d h = (cam == 0 ? P2 : P3) * R0 * Tr * X;
          const Eigen::Vector2d expected = h.head<2>() / h.z();
          const CameraModel model(calib.cameras[static_cast<std::size_t>(cam)].intrinsics);
          const Eigen::Vector3d p_C = calib.T_C_L(static_cast<std::size_t>(cam)) * X.head<3>();
          ASSERT_GT(p_C.z(), 0.0);
          EXPECT_LT((model.distort(p_C) - expected).norm(), 1e-3) << cam << ": " << X.transpose();
          ++compared;
        }
      }
  EXPECT_EQ(compared, 240);
}
