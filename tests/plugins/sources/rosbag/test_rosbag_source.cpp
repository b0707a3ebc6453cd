// The rosbag source against a real bag (lz4 chunks, Luminar PointCloud2) and against bags
// the simulator wrote (round trip: what the simulator put in comes back bit for bit).
#include <fstream>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/Image.h>

#include "semesh/io/rosbag/bag_messages.hpp"
#include "semesh/calibration.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/pipeline.hpp"
#include "sim_recording.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

const std::string kLuminarBag = std::string(SEMESH_SHARED_DIR) + "/data/embag-luminar-bag/test.bag";

std::unique_ptr<DataSource> bagSource(const std::string& params, const Calibration& calib = Calibration{}) {
  return makeStage<DataSource>(StageKind::DataSource, "rosbag", params, calib);
}

std::string errorOf(const std::string& params) {
  try {
    bagSource(params);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RosbagSource, ReadsTheRealLuminarBagWithLz4Chunks) {
  sharedData("embag-luminar-bag/test.bag");
  auto src = bagSource("{path: " + kLuminarBag + ", topics: {lidar: /luminar_pointcloud}, lidar_only: true, min_range: 0}");
  RunReport report;
  src->start(report);
  SensorEvent e;
  std::size_t scans = 0;
  while (src->next(e)) {
    const auto& s = std::get<LidarScan>(e);
    ++scans;
    EXPECT_GT(s.cloud->size(), 30000u);
    // time_sec + time_nsec are absolute: the stamp is the first point's time, the others follow.
    std::int32_t lo = 0, hi = 0;
    std::uint16_t max_ring = 0;
    for (const auto& p : s.cloud->points) {
      lo = std::min(lo, p.t_ns);
      hi = std::max(hi, p.t_ns);
      max_ring = std::max(max_ring, p.ring);
    }
    EXPECT_EQ(lo, 0);
    EXPECT_GT(hi, 1000000);      // a sweep lasts some milliseconds...
    EXPECT_LT(hi, 200000000);    // ...but not more than a fifth of a second
    EXPECT_GT(max_ring, 0);      // laser_id was taken as the ring
    EXPECT_GT(s.stamp, 1583971569LL * kNsPerSecond);
  }
  src->finish();
  EXPECT_EQ(scans, 5u);
  EXPECT_GT(report.counter("source.points_in"), 5 * 30000);
}

TEST(RosbagSource, TopicProblemsAreConfigErrorsListingTheBag) {
  sharedData("embag-luminar-bag/test.bag");
  const std::string missing = errorOf("{path: " + kLuminarBag + ", topics: {lidar: /luminar_pointclod}, lidar_only: true}");
  EXPECT_NE(missing.find("topic '/luminar_pointclod' is not in"), std::string::npos) << missing;
  EXPECT_NE(missing.find("did you mean '/luminar_pointcloud'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("/base_scan (sensor_msgs/LaserScan)"), std::string::npos) << missing;
  const std::string type = errorOf("{path: " + kLuminarBag + ", topics: {lidar: /base_scan}, lidar_only: true}");
  EXPECT_NE(type.find("topic '/base_scan' has type sensor_msgs/LaserScan, expected sensor_msgs/PointCloud2"), std::string::npos) << type;
  const std::string no_imu = errorOf("{path: " + kLuminarBag + ", topics: {lidar: /luminar_pointcloud}}");
  EXPECT_NE(no_imu.find("no IMU topic given"), std::string::npos) << no_imu;
  const std::string bad_key = errorOf("{path: " + kLuminarBag + ", topics: {lidr: /x}}");
  EXPECT_NE(bad_key.find("unknown key 'lidr' (did you mean 'lidar'?)"), std::string::npos) << bad_key;
}

TEST(RosbagSource, TruncatedOrBogusBagsGiveAClearError) {
  TempDir d;
  const auto& rec = smallRecording();
  std::ifstream in(rec.file("recording.bag"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  writeFile(d.file("cut.bag"), bytes.substr(0, bytes.size() / 2));
  writeFile(d.file("text.bag"), "this is not a bag\n");
  for (const char* f : {"cut.bag", "text.bag"}) {
    const std::string e = errorOf("{path: " + d.file(f) + "}");
    EXPECT_NE(e.find(d.file(f) + ": error: cannot open the bag"), std::string::npos) << e;
    EXPECT_NE(e.find("rosbag reindex"), std::string::npos) << e;
  }
}

TEST(RosbagSource, SimulatorRoundTripIsBitExact) {
  const auto& rec = smallRecording();
  const Calibration calib = loadCalibration(rec.file("camchain.yaml"), rec.file("lidar_imu.yaml"));
  auto src = bagSource("{path: " + rec.file("recording.bag") + ", topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}, min_range: 0}", calib);
  // What the simulator generates, recomputed in memory with the same seed.
  const sim::SimOptions& o = rec.options;
  const sim::SimWorld world(o);
  const sim::Scene& scene = world.scene;
  const sim::Trajectory& traj = world.trajectory;
  const sim::RayCaster& caster = world.caster;
  const sim::LidarSim lidar(o.lidar, sim::simLidarExtrinsic());
  const auto imu = sim::simulateImu(traj, o.imu, o.epoch, o.seed);
  sim::CameraOptions co = o.camera;
  co.T_C_I = sim::simCameraExtrinsic(0);
  const sim::CameraSim cam(co);
  RunReport report;
  src->start(report);
  SensorEvent e;
  std::size_t n_imu = 0, n_scan = 0, n_frame = 0;
  while (src->next(e)) {
    if (const auto* m = std::get_if<ImuSample>(&e)) {
      ASSERT_LT(n_imu, imu.size());
      EXPECT_EQ(m->stamp, imu[n_imu].stamp);
      EXPECT_EQ(m->gyro, imu[n_imu].gyro);
      EXPECT_EQ(m->accel, imu[n_imu].accel);
      ++n_imu;
    } else if (const auto* s = std::get_if<LidarScan>(&e)) {
      const sim::SimulatedScan truth = lidar.scan(caster, scene, traj, n_scan * (1.0 / o.lidar.rate_hz), o.epoch, o.seed, n_scan);  // as the simulator times it
      EXPECT_EQ(s->stamp, truth.stamp);
      std::size_t k = 0;
      for (std::size_t i = 0; i < truth.points.size(); ++i) {
        if (truth.points[i].isZero()) continue;  // no return: zero in the cloud, dropped and counted
        ASSERT_LT(k, s->cloud->size());
        const LidarPoint& p = (*s->cloud)[k++];
        EXPECT_EQ(p.x, truth.points[i].x());
        EXPECT_EQ(p.y, truth.points[i].y());
        EXPECT_EQ(p.z, truth.points[i].z());
        EXPECT_EQ(p.t_ns, static_cast<std::int32_t>(truth.t_ns[i]));
        EXPECT_EQ(p.ring, i / static_cast<std::size_t>(truth.columns));
        EXPECT_EQ(p.intensity, truth.intensity[i]);
      }
      EXPECT_EQ(k, s->cloud->size());
      ++n_scan;
    } else if (const auto* f = std::get_if<CameraFrame>(&e)) {
      const sim::RenderedFrame truth = cam.render(caster, scene, ClassTable::ade20k(), traj, co.phase_s + n_frame / co.rate_hz, o.epoch);
      EXPECT_EQ(f->stamp, truth.stamp);
      EXPECT_EQ(f->camera_index, 0);
      ASSERT_EQ(f->image.size(), truth.image.size());
      EXPECT_EQ(cv::norm(f->image, truth.image, cv::NORM_INF), 0.0);
      ++n_frame;
    }
  }
  src->finish();
  EXPECT_EQ(n_imu, imu.size());
  EXPECT_EQ(n_scan, 20u);
  EXPECT_EQ(n_frame, 20u);
  EXPECT_GT(report.counter("source.points_dropped_zero_range"), 0);
}

TEST(RosbagSource, UnknownImageEncodingNamesTopicAndEncoding) {
  TempDir d;
  {
    rosbag::Bag bag(d.file("yuv.bag"), rosbag::bagmode::Write);
    sensor_msgs::Image img;
    img.header.stamp = ros::Time(10, 0);
    img.encoding = "yuv422";
    img.width = 2;
    img.height = 2;
    img.step = 4;
    img.data.assign(8, 0);
    bag.write("/cam/image", img.header.stamp, img);
    sensor_msgs::PointCloud2 pc;
    pc.header.stamp = ros::Time(10, 0);
    bag.write("/points", pc.header.stamp, pc);
  }
  auto src = bagSource("{path: " + d.file("yuv.bag") + ", topics: {lidar: /points, cameras: [/cam/image]}, lidar_only: true}");
  RunReport report;
  src->start(report);
  SensorEvent e;
  try {
    while (src->next(e)) {
    }
    FAIL() << "no error for yuv422";
  } catch (const DataError& ex) {
    EXPECT_NE(std::string(ex.what()).find("/cam/image: error: unsupported image encoding 'yuv422'"), std::string::npos) << ex.what();
  }
}

TEST(RosbagSource, DecodesCameraImagesOnlyWhenAStageReadsTheirPixels) {
  // Masks from disk and direct projection read a frame's stamp and camera, not its pixels:
  // the pipeline then tells the source to leave the images undecoded. An observer (a
  // viewer) or a model that segments images needs them, and gets them.
  const auto& rec = smallRecording();
  TempDir d;
  const std::string base = "calibration: {camchain: " + rec.file("camchain.yaml") + ", lidar_imu: " + rec.file("lidar_imu.yaml") + "}\n"
                           "source: {plugin: rosbag, path: " + rec.file("recording.bag") +
                           ", topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}}\n"
                           "odometry: {plugin: trajectory_file, path: " + rec.file("gt_trajectory.tum") + "}\n"
                           "masks: {plugin: coco_panoptic, path: " + rec.file("masks") + "}\n"
                           "transfer: {plugin: direct_projection}\n";
  auto firstImage = [&](const std::string& extra) {
    writeFile(d.file("p.yaml"), base + extra);
    Pipeline p = buildPipeline(loadPipelineConfig(d.file("p.yaml")), builtRegistry(), d.file("out"));
    RunReport report;
    p.source->start(report);
    SensorEvent e;
    while (p.source->next(e))
      if (const auto* f = std::get_if<CameraFrame>(&e)) return f->image;
    ADD_FAILURE() << "no camera frame";
    return cv::Mat();
  };
  EXPECT_TRUE(firstImage("").empty());
  const cv::Mat watched = firstImage("observers: [{plugin: test_observer, file: " + d.file("seen.txt") + "}]\n");
  EXPECT_EQ(watched.cols, rec.options.camera.width);
  EXPECT_EQ(watched.rows, rec.options.camera.height);
}
