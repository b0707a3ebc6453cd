// A KITTI odometry sequence folder (velodyne/*.bin, times.txt, poses.txt of the left
// camera, calib.txt) read with nothing but its path: the folder source stamps the scans
// from times.txt and gives them no per-point times, the trajectory file detects KITTI,
// finds times.txt and calib.txt beside the poses and turns the camera's poses into the
// LiDAR's. Built on a ray-cast box room whose LiDAR poses are known.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "semesh/util/ply.hpp"
#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using namespace semesh::test;
namespace fs = boost::filesystem;

namespace {

constexpr int kScans = 12;
const Eigen::Vector3d kRoomMin(-5, -4, -1.5), kRoomMax(5, 4, 2.0);

Eigen::Isometry3d lidarPose(int i) {  // T_L0_Li: forward along x, turning slowly
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.03 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.15 * i, 0.02 * i, 0.0);
  return T;
}

Eigen::Isometry3d veloToCam() {  // KITTI-like Tr: camera x right, y down, z forward
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  T.translation() = Eigen::Vector3d(0.01, -0.07, -0.27);
  return T;
}

double boxDistance(const Eigen::Vector3d& p) {  // to the room's nearest wall, floor or ceiling
  const Eigen::Vector3d lo = p - kRoomMin, hi = kRoomMax - p;
  return std::min(lo.cwiseAbs().minCoeff(), hi.cwiseAbs().minCoeff());
}

void writeRow(std::ofstream& out, const Eigen::Matrix<double, 3, 4>& m) {
  out.precision(12);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out << m(r, c) << (r == 2 && c == 3 ? "\n" : " ");
}

/// The room seen from each pose by a 32-beam, 720-column sensor, written as KITTI does.
void writeSequence(const std::string& root, bool with_calib, bool with_times) {
  fs::create_directories(root + "/velodyne");
  std::ofstream times(root + "/times.txt"), poses(root + "/poses.txt");
  const Eigen::Isometry3d Tr = veloToCam();
  for (int i = 0; i < kScans; ++i) {
    const Eigen::Isometry3d T = lidarPose(i);
    std::vector<float> raw;
    for (int b = 0; b < 32; ++b)
      for (int a = 0; a < 720; ++a) {
        const double el = (-25.0 + 50.0 * b / 31) * M_PI / 180, az = a * 2 * M_PI / 720;
        const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const Eigen::Vector3d dw = T.linear() * d, o = T.translation();
        double t = 1e9;
        for (int k = 0; k < 3; ++k) {
          if (dw[k] > 1e-9) t = std::min(t, (kRoomMax[k] - o[k]) / dw[k]);
          if (dw[k] < -1e-9) t = std::min(t, (kRoomMin[k] - o[k]) / dw[k]);
        }
        const Eigen::Vector3d p = d * t;
        raw.insert(raw.end(), {float(p.x()), float(p.y()), float(p.z()), 0.5f});
      }
    char name[32];
    std::snprintf(name, sizeof(name), "/velodyne/%06d.bin", i);
    std::ofstream(root + name, std::ios::binary).write(reinterpret_cast<const char*>(raw.data()), raw.size() * sizeof(float));
    times << 0.1 * i + 0.05 << "\n";
    writeRow(poses, (Tr * T * Tr.inverse()).matrix().topRows<3>());  // the left camera's pose, as KITTI's
  }
  times.close();
  if (!with_times) fs::remove(root + "/times.txt");
  if (with_calib) {
    std::ofstream calib(root + "/calib.txt");
    calib << "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\nTr: ";
    writeRow(calib, Tr.matrix().topRows<3>());
  }
}

}  // namespace

TEST(KittiSequence, FolderSourceReadsTheSequenceAsItIs) {
  TempDir d;
  writeSequence(d.file("00"), true, true);
  auto src = makeStage<DataSource>(StageKind::DataSource, "folder", "{path: " + d.file("00") + "}");
  RunReport report;
  src->start(report);
  SensorEvent e;
  int scans = 0;
  while (src->next(e)) {
    const auto& scan = std::get<LidarScan>(e);  // no IMU file, no camera: scans only
    EXPECT_EQ(scan.stamp, fromSeconds(0.1 * scans + 0.05));
    EXPECT_GT(scan.cloud->size(), 20000u);
    std::int32_t hi = 0;
    for (const auto& p : scan.cloud->points) hi = std::max(hi, std::abs(p.t_ns));
    EXPECT_EQ(hi, 0) << "KITTI's scans are motion-compensated: no per-point times";
    ++scans;
  }
  src->finish();
  EXPECT_EQ(scans, kScans);
}

TEST(KittiSequence, TimesFileCountMustMatchTheScans) {
  TempDir d;
  writeSequence(d.file("00"), true, true);
  fs::remove(d.file("00/velodyne/000003.bin"));
  try {
    makeStage<DataSource>(StageKind::DataSource, "folder", "{path: " + d.file("00") + "}");
    FAIL() << "a times.txt with more lines than scans was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("times.txt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("12 times for 11 scans"), std::string::npos) << e.what();
  }
}

TEST(KittiSequence, CameraPosesBecomeLidarPosesWithCalibTr) {
  TempDir d;
  writeSequence(d.file("00"), true, true);
  auto odo = makeStage<Odometry>(StageKind::Odometry, "trajectory_file", "{path: " + d.file("00/poses.txt") + "}");
  for (int i = 0; i < kScans; ++i) {
    const auto T = odo->poseAt(fromSeconds(0.1 * i + 0.05));
    ASSERT_TRUE(T) << "scan " << i;
    EXPECT_LT((T->matrix() - lidarPose(i).matrix()).cwiseAbs().maxCoeff(), 1e-6) << "scan " << i;
  }
}

TEST(KittiSequence, WithoutCalibThePosesAreTheLidars) {
  TempDir d;
  writeSequence(d.file("00"), false, true);
  auto odo = makeStage<Odometry>(StageKind::Odometry, "trajectory_file", "{path: " + d.file("00/poses.txt") + "}");
  const auto T = odo->poseAt(fromSeconds(0.1 * 5 + 0.05));
  ASSERT_TRUE(T);
  const Eigen::Isometry3d camera = veloToCam() * lidarPose(5) * veloToCam().inverse();
  EXPECT_LT((T->matrix() - camera.matrix()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(KittiSequence, MissingTimesNamesTheFileAndTheKey) {
  TempDir d;
  writeSequence(d.file("00"), true, false);
  try {
    makeStage<Odometry>(StageKind::Odometry, "trajectory_file", "{path: " + d.file("00/poses.txt") + "}");
    FAIL() << "KITTI poses without stamps were accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("times"), std::string::npos) << what;
    EXPECT_NE(what.find("poses.txt"), std::string::npos) << what;
    EXPECT_NE(what.find("no times.txt beside it"), std::string::npos) << what;
  }
  try {
    makeStage<DataSource>(StageKind::DataSource, "folder", "{path: " + d.file("00") + "}");
    FAIL() << "velodyne/ without stamps was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no times.txt"), std::string::npos) << e.what();
  }
}

TEST(KittiSequence, OnePipelineLineMeshesTheRoom) {
  TempDir d;
  writeSequence(d.file("00"), true, true);
  writeFile(d.file("kitti.yaml"),
            "name: kitti\nsource: {plugin: folder, path: 00}\nodometry: {plugin: trajectory_file, path: 00/poses.txt}\n"
            "map: {voxel_size: 0.1}\nintegrator: {plugin: semantic_tsdf}\nmesher: {plugin: marching_cubes}\n"
            "exporters: [{plugin: ply}]\n");
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' run " + d.file("kitti.yaml") + " --out " + d.file("out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("is a KITTI sequence"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("converted to the LiDAR's"), std::string::npos) << r.output;
  const SemanticMesh mesh = readSemanticMeshPly(d.file("out/mesh.ply"));
  ASSERT_GT(mesh.vertices.size(), 10000u);
  std::size_t near = 0;
  for (const auto& v : mesh.vertices) near += boxDistance(Eigen::Vector3d(v.x, v.y, v.z)) < 0.05;
  // Wrong frames (camera poses taken as the LiDAR's) put the walls metres apart.
  EXPECT_GT(double(near) / mesh.vertices.size(), 0.99) << near << " of " << mesh.vertices.size();
}

TEST(KittiSequence, InfoSaysWhatTheSequenceHolds) {
  TempDir d;
  writeSequence(d.file("00"), true, true);
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' info " + d.file("00"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("KITTI sequence"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("velodyne/  12 scans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("times.txt  12, 0.050 to 1.150 s, 10.0 Hz times"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("poses.txt  12 poses"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("with Tr"), std::string::npos) << r.output;
  writeFile(d.file("kitti.yaml"), "source: {plugin: folder, path: 00}\nodometry: {plugin: trajectory_file, path: 00/poses.txt}\n");
  const auto with = runCommand(std::string("'") + SEMESH_CLI + "' info " + d.file("00") + " --pipeline " + d.file("kitti.yaml"));
  ASSERT_EQ(with.exit_code, 0) << with.output;
  EXPECT_NE(with.output.find("12 poses, 0.050 to 1.150 s; covers 12 of 12 scans"), std::string::npos) << with.output;
  const auto bad = runCommand(std::string("'") + SEMESH_CLI + "' info " + d.file("00/velodyne"));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("is neither a recording folder"), std::string::npos) << bad.output;
}
