// semesh eval labels on a hand-built scan whose every figure is counted by hand: the
// transfer's labels, and (MapLabels) the labels a mesh gives the same points.
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include "semesh/errors.hpp"
#include "semesh/eval/label_metrics.hpp"
#include "semesh/point_types.hpp"
#include "semesh/util/trajectory.hpp"
#include "test_support.hpp"

using namespace semesh;

namespace {

constexpr std::uint16_t kWall = 0, kFloor = 3, kRailing = 38, kNone = kNoLabel;
constexpr Timestamp kStamp = 1000000000;  // the scan's first point; 4 columns at 10 Hz
constexpr std::int32_t kColumnNs = 25000000;

/// Two rings of four columns: the ground truth, the transfer's labels and the views.
struct Scan {
  std::uint16_t gt[2][4] = {{kWall, kWall, kRailing, kRailing}, {kWall, kWall, kFloor, kFloor}};
  std::uint16_t label[2][4] = {{kWall, kRailing, kRailing, kNone}, {kWall, kWall, kFloor, kRailing}};
  int views[2][4] = {{1, 1, 1, 1}, {0, 1, 1, 1}};  // ring 1, column 0 is outside every image
  float z[2] = {1.05f, 3.0f};                      // in the LiDAR frame
};

void writeRecording(const test::TempDir& dir, const Scan& s) {
  test::writeFile(dir.file("recording.json"), R"({"lidar": {"columns": 4, "rate_hz": 10}})");
  boost::filesystem::create_directories(dir.file("gt_labels"));
  boost::filesystem::create_directories(dir.file("labelled"));
  std::ofstream gt(dir.file("gt_labels/" + std::to_string(kStamp) + ".bin"), std::ios::binary);
  LabelledCloud cloud;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 4; ++c) {
      char entry[12] = {};
      std::memcpy(entry, &s.gt[r][c], 2);
      gt.write(entry, sizeof entry);
      LabelledPoint p;
      p.x = static_cast<float>(c);
      p.y = 0;
      p.z = s.z[r];
      p.label = s.label[r][c];
      p.views = static_cast<std::uint8_t>(s.views[r][c]);
      p.ring = static_cast<std::uint16_t>(r);
      p.t_ns = c * kColumnNs;
      cloud.push_back(p);
    }
  pcl::PCDWriter().writeBinary(dir.file("labelled/" + std::to_string(kStamp) + ".pcd"), cloud);
}

}  // namespace

TEST(LabelMetrics, PerClassPrecisionIsOfTheLabelAndRecallOfTheClassInView) {
  test::TempDir dir;
  writeRecording(dir, Scan{});
  const auto m = eval::evaluateLabels(dir.file("labelled"), dir.file("gt_labels"));
  EXPECT_EQ(m.in_view, 7u);
  EXPECT_EQ(m.labelled, 6u);
  EXPECT_EQ(m.correct, 4u);
  const auto j = m.toJson(ClassTable::ade20k());
  const auto& railing = j["per_class"]["railing"];
  EXPECT_EQ(railing["in_view"], 2);
  EXPECT_EQ(railing["predicted"], 3);  // given to a wall, a railing and a floor point
  EXPECT_DOUBLE_EQ(railing["precision"].get<double>(), 1.0 / 3);
  EXPECT_DOUBLE_EQ(railing["recall"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(railing["coverage"].get<double>(), 0.5);
  const auto& wall = j["per_class"]["wall"];
  EXPECT_DOUBLE_EQ(wall["precision"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(wall["recall"].get<double>(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(wall["accuracy"].get<double>(), 2.0 / 3);  // one of its three labelled points is called railing
  EXPECT_EQ(j["confusion"]["floor"]["railing"], 1);
}

TEST(LabelMetrics, TheMapsLabelsAreLookedUpWhereTheTrajectoryPutsThePoints) {
  test::TempDir dir;
  writeRecording(dir, Scan{});
  // The map: one railing-labelled square at world z = 0; the platform 1 m above it (the
  // LiDAR frame is the IMU frame), so ring 0 (z = 1.05 m) lies 5 cm from it, ring 1 far.
  SemanticMesh mesh;
  for (auto [x, y] : {std::pair{-10.f, -10.f}, {10.f, -10.f}, {10.f, 10.f}, {-10.f, 10.f}}) {
    MeshVertex v;
    v.x = x;
    v.y = y;
    v.z = 0;
    mesh.vertices.push_back(v);
  }
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  mesh.face_label = {kRailing, kRailing};
  mesh.face_instance = {0, 0};
  std::vector<StampedPose> trajectory(2);
  trajectory[0].stamp = kStamp / 2;
  trajectory[1].stamp = 2 * kStamp;
  for (auto& p : trajectory) p.T_W_I.translation() = Eigen::Vector3d(0, 0, -1);
  const eval::MapLabels map(mesh, trajectory, Eigen::Isometry3d::Identity(), 0.1f);
  const auto m = eval::evaluateLabels(dir.file("labelled"), dir.file("gt_labels"), 0, 0, &map);
  EXPECT_EQ(m.in_view, 7u);  // the transfer's in-view set
  EXPECT_EQ(m.off_map, 3u);  // ring 1's in-view points
  EXPECT_EQ(m.labelled, 4u);
  EXPECT_EQ(m.correct, 2u);  // ring 0's railing points
  const auto j = m.toJson(ClassTable::ade20k());
  EXPECT_EQ(j["per_class"]["railing"]["predicted"], 4);
  EXPECT_DOUBLE_EQ(j["per_class"]["railing"]["recall"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["per_class"]["railing"]["precision"].get<double>(), 0.5);
  // A scan outside the trajectory is an error naming the file.
  trajectory[0].stamp = kStamp + 200000000;
  const eval::MapLabels late(mesh, trajectory, Eigen::Isometry3d::Identity(), 0.1f);
  try {
    eval::evaluateLabels(dir.file("labelled"), dir.file("gt_labels"), 0, 0, &late);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(kStamp) + ".pcd"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside the trajectory"), std::string::npos) << e.what();
  }
}
