// The folder source on real scans: PCD files with ring and absolute per-point timestamps
// (PJLab SensorsCalibration), KITTI .bin scans (no per-point time: azimuth), imu.csv.
#include <gtest/gtest.h>

#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using namespace semesh::test;
namespace fs = boost::filesystem;

namespace {

std::unique_ptr<DataSource> folderSource(const std::string& params) {
  return makeStage<DataSource>(StageKind::DataSource, "folder", params);
}

std::vector<SensorEvent> readAll(DataSource& src, RunReport& report) {
  src.start(report);
  std::vector<SensorEvent> out;
  SensorEvent e;
  while (src.next(e)) out.push_back(e);
  src.finish();
  return out;
}

}  // namespace

TEST(FolderSource, RealPcdScansWithRingAndAbsoluteTimestamps) {
  const std::string real = sharedData("sensorscalib-pjlab/lidar2imu/auto_calib/data/top_center_lidar");
  TempDir d;
  fs::create_directories(d.file("rec/lidar"));
  std::string stamps;
  int k = 0;
  for (const char* ms : {"468", "568", "668", "768", "868"}) {
    const std::string name = std::string("2021-10-26-16-21-29-") + ms + ".pcd";
    fs::create_symlink(real + "/" + name, d.file("rec/lidar/" + name));
    stamps += std::to_string(1635236489LL * kNsPerSecond + (468 + 100 * k++) * 1000000LL) + "\n";
  }
  writeFile(d.file("rec/lidar/timestamps.txt"), stamps);
  writeFile(d.file("rec/imu.csv"), "stamp_ns,gx,gy,gz,ax,ay,az\n1635236489400000000,0,0,0,0,0,9.8\n1635236489410000000,0.01,0,0,0,0,9.8\n");
  auto src = folderSource("{path: " + d.file("rec") + "}");
  RunReport report;
  const auto events = readAll(*src, report);
  std::size_t scans = 0, imu = 0;
  for (const auto& e : events) {
    if (std::holds_alternative<ImuSample>(e)) ++imu;
    if (const auto* s = std::get_if<LidarScan>(&e)) {
      ++scans;
      EXPECT_GT(s->cloud->size(), 70000u);
      std::int32_t hi = 0;
      std::uint16_t max_ring = 0;
      for (const auto& p : s->cloud->points) {
        hi = std::max(hi, p.t_ns);
        max_ring = std::max(max_ring, p.ring);
      }
      EXPECT_GT(hi, 50000000) << "a 10 Hz sweep spans most of 100 ms";
      EXPECT_LT(hi, 150000000);
      EXPECT_GE(max_ring, 31);  // a multi-beam sensor
    }
  }
  EXPECT_EQ(scans, 5u);
  EXPECT_EQ(imu, 2u);
  EXPECT_GT(report.counter("source.points_in"), 5 * 80000);
}

TEST(FolderSource, KittiBinScansGetAzimuthTimes) {
  const std::string bin = sharedData("kitti-object-3frames/training/velodyne/000000.bin");
  TempDir d;
  fs::create_directories(d.file("rec/lidar"));
  fs::create_symlink(bin, d.file("rec/lidar/1000000000.bin"));
  auto src = folderSource("{path: " + d.file("rec") + ", lidar_only: true, min_range: 0}");
  RunReport report;
  const auto events = readAll(*src, report);
  ASSERT_EQ(events.size(), 1u);
  const auto& s = std::get<LidarScan>(events[0]);
  EXPECT_EQ(s.stamp, kNsPerSecond);
  EXPECT_EQ(s.cloud->size() + static_cast<std::size_t>(report.counter("source.points_dropped_zero_range")), 115384u);
  std::int32_t hi = 0;
  for (const auto& p : s.cloud->points) hi = std::max(hi, p.t_ns);
  EXPECT_GT(hi, 95000000);  // a full 360 degree sweep spans the whole scan period
}

TEST(FolderSource, BadFilesAreNamedWithLine) {
  TempDir d;
  fs::create_directories(d.file("rec/lidar"));
  writeFile(d.file("rec/lidar/a.bin"), std::string(16, '\0'));
  auto expectError = [&](const std::string& params, const std::string& part) {
    try {
      auto s = folderSource(params);
      RunReport r;
      readAll(*s, r);
      ADD_FAILURE() << "no error, expected: " << part;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectError("{path: " + d.file("rec") + ", lidar_only: true}", "scan file names must be stamps");
  writeFile(d.file("rec/lidar/timestamps.txt"), "1.0\n2.0\n");
  expectError("{path: " + d.file("rec") + ", lidar_only: true}", "2 stamps for 1 scans");
  writeFile(d.file("rec/lidar/timestamps.txt"), "1.5\n");
  writeFile(d.file("rec/imu.csv"), "1.0, 0, 0, 0, 0, 0, 9.8\n1.1, 0, 0, zero, 0, 0, 9.8\n");
  expectError("{path: " + d.file("rec") + "}", "imu.csv:2: error: expected: stamp, gx, gy, gz, ax, ay, az");
  writeFile(d.file("rec/imu.csv"), "1.0, 0, 0, 0, 0, 0, 9.8\n");
  writeFile(d.file("rec/lidar/a.bin"), std::string(15, '\0'));
  expectError("{path: " + d.file("rec") + "}", "a.bin: error: a KITTI .bin holds float32 x y z intensity records");
  expectError("{path: " + d.file("nothing") + "}", "is not a folder");
}
