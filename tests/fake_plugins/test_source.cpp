// Test data source: a plane seen by a LiDAR moving along x, with IMU and camera frames.
// Emits events in time order unless `shuffle` is set, and can fail or dawdle on request.
#include <chrono>
#include <thread>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class TestSource : public DataSource {
 public:
  explicit TestSource(const StageInit& init)
      : scans_(static_cast<int>(init.params.getInt("scans"))),
        points_(static_cast<int>(init.params.getInt("points"))),
        fail_at_(static_cast<int>(init.params.getInt("fail_at_scan"))),
        sleep_ms_(static_cast<int>(init.params.getInt("sleep_ms"))),
        swap_pairs_(init.params.getBool("swap_pairs")),
        nan_points_(static_cast<int>(init.params.getInt("nan_points"))), nan_imu_every_(static_cast<int>(init.params.getInt("nan_imu_every"))),
        late_scans_(static_cast<Timestamp>(init.params.getInt("late_scans_ms")) * 1000000) {
    // -1: the source does not say; 0/1 (cameras: a count) what it says it delivers.
    if (const auto imu = init.params.getInt("says_imu"); imu >= 0) streams_.imu = imu != 0;
    if (const auto cams = init.params.getInt("says_cameras"); cams >= 0) streams_.cameras = static_cast<std::size_t>(cams);
    build();
  }
  Streams streams() const override { return streams_; }
  bool next(SensorEvent& e) override {
    if (pos_ >= events_.size()) return false;
    if (const auto* s = std::get_if<LidarScan>(&events_[pos_])) {
      const int n = static_cast<int>(s->stamp / 100000000LL) - 10;  // scan number
      if (n == fail_at_) throw DataError("test_source", "simulated unreadable message at scan " + std::to_string(n));
      if (sleep_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    }
    e = events_[pos_++];
    return true;
  }
  std::optional<std::size_t> expectedScans() const override { return static_cast<std::size_t>(scans_); }

 private:
  void build() {
    // Stamps: scans at 1.0 s + k * 0.1 s; IMU every 10 ms; camera at 0.05 s past each scan.
    const Timestamp t0 = kNsPerSecond;
    int imu_n = 0;
    for (Timestamp t = t0 - 50000000; t <= t0 + scans_ * 100000000LL; t += 10000000) {
      ImuSample imu;
      imu.stamp = t;
      imu.accel = Eigen::Vector3d(0, 0, 9.81);
      if (nan_imu_every_ > 0 && ++imu_n % nan_imu_every_ == 0) imu.gyro.y() = (imu_n / nan_imu_every_) % 2 ? NAN : INFINITY;
      events_.emplace_back(imu);
    }
    for (int k = 0; k < scans_; ++k) {
      LidarScan scan;
      scan.stamp = t0 + k * 100000000LL;
      for (int i = 0; i < points_; ++i) {
        LidarPoint p;
        p.x = 2.0f;
        p.y = -1.0f + 2.0f * static_cast<float>(i) / static_cast<float>(points_);
        p.z = 0.1f * static_cast<float>(i % 7);
        p.intensity = 1.0f;
        p.t_ns = static_cast<std::int32_t>(i * (99000000LL / points_));
        p.ring = static_cast<std::uint16_t>(i % 16);
        scan.cloud->push_back(p);
      }
      for (int i = 0; i < nan_points_; ++i) {
        LidarPoint p;
        p.x = std::numeric_limits<float>::quiet_NaN();
        p.y = p.z = 0;
        p.t_ns = 0;
        scan.cloud->push_back(p);
      }
      events_.emplace_back(scan);
      CameraFrame f;
      f.stamp = scan.stamp + 50000000;
      f.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar(k, k, k));
      events_.emplace_back(f);
    }
    // Every second scan (k odd) may be stored late, as a recorder does under load.
    auto arrival = [&](const SensorEvent& e) {
      const auto* scan = std::get_if<LidarScan>(&e);
      const bool odd = scan && ((scan->stamp - t0) / 100000000LL) % 2 == 1;
      return stampOf(e) + (odd ? late_scans_ : 0);
    };
    std::stable_sort(events_.begin(), events_.end(), [&](const SensorEvent& a, const SensorEvent& b) { return arrival(a) < arrival(b); });
    if (swap_pairs_)
      for (std::size_t i = 0; i + 1 < events_.size(); i += 2) std::swap(events_[i], events_[i + 1]);
  }

  Streams streams_;
  int scans_, points_, fail_at_, sleep_ms_;
  bool swap_pairs_;
  int nan_points_;
  int nan_imu_every_;
  Timestamp late_scans_;
  std::vector<SensorEvent> events_;
  std::size_t pos_ = 0;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("scans", 5, "number of LiDAR scans").range(0, 100000),
          ParamSpec::integer("points", 100, "points per scan").range(1, 1000000),
          ParamSpec::integer("fail_at_scan", -1, "throw a DataError when this scan is read (-1: never)"),
          ParamSpec::integer("sleep_ms", 0, "pause before each scan, ms").range(0, 10000),
          ParamSpec::boolean("swap_pairs", false, "swap neighbouring events (out-of-order input)"),
          ParamSpec::integer("nan_points", 0, "NaN points appended to each scan").range(0, 1000),
          ParamSpec::integer("nan_imu_every", 0, "every n-th IMU sample has a NaN or infinite rate (0: none)").range(0, 1000000),
          ParamSpec::integer("late_scans_ms", 0, "every second scan is stored this late (ms)").range(0, 10000),
          ParamSpec::text("mode", "plane", "scene kind").oneOf({"plane", "box"}),
          ParamSpec::integer("says_imu", -1, "streams(): whether IMU data comes (0, 1; -1: not said)").range(-1, 1),
          ParamSpec::integer("says_cameras", -1, "streams(): how many cameras (-1: not said)").range(-1, 16)};
}

}  // namespace

SEMESH_PLUGIN(TestSource, "test_source", semesh::StageKind::DataSource, "synthetic events for framework tests", schema)
