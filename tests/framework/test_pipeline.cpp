// The runner: timestamp order, camera buffering, bad points, interrupts, failures.
#include <atomic>
#include <functional>
#include <chrono>
#include <thread>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semesh/host/pipeline.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::readFile;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

struct PipelineRun {
  TempDir dir;
  std::string out;
  RunResult result;
  std::string error;
  nlohmann::json report;

  /// Called on the built pipeline before it runs: stages made here, not by plugins.
  std::function<void(Pipeline&)> adjust;

  void go(const std::string& extra_yaml, const std::vector<std::string>& overrides = {},
          const std::atomic<bool>* interrupt = nullptr) {
    const std::string file = dir.file("p.yaml");
    writeFile(file, "name: runner-test\n"
                    "source: {plugin: test_source, scans: 6, points: 50}\n"
                    "odometry: {plugin: test_odometry, log: odo.log}\n"
                    "exporters: [{plugin: test_exporter}]\n"
                    "observers: [{plugin: test_observer, file: seen.txt}]\n" +
                        extra_yaml);
    out = dir.file("out");
    static const PluginRegistry registry({SEMESH_TEST_PLUGIN_DIR});
    Pipeline p = buildPipeline(loadPipelineConfig(file, overrides), registry, out);
    if (adjust) adjust(p);
    RunOptions opt;
    opt.out_dir = out;
    opt.progress_on_terminal = false;
    opt.interrupt = interrupt;
    try {
      runPipeline(p, opt, result);
    } catch (const std::exception& e) {
      error = e.what();
    }
    report = nlohmann::json::parse(readFile(out + "/report.json"));
  }
  std::vector<std::string> lines(const std::string& name) const {
    std::vector<std::string> v;
    std::istringstream in(readFile(dir.file(name)));
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  }
};

}  // namespace

TEST(Pipeline, RunsEveryScanAndWritesReportAndTrajectory) {
  PipelineRun r;
  r.go("");
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.result.scans_processed, 6u);
  EXPECT_FALSE(r.result.interrupted);
  EXPECT_EQ(r.report["scans"], 6);
  EXPECT_FALSE(r.report["partial"].get<bool>());
  EXPECT_EQ(r.report["scans_dropped"]["total"], 0);
  EXPECT_EQ(r.report["points"], 300);
  EXPECT_GT(r.report["peak_rss_bytes"].get<double>(), 0);
  EXPECT_NEAR(r.report["recording_seconds"].get<double>(), 0.65, 0.011);  // IMU from 0.95 s to 1.6 s
  EXPECT_TRUE(r.report["stages"].contains("source"));
  EXPECT_EQ(r.report["stages"]["source"]["plugin"], "test_source");
  EXPECT_EQ(readFile(r.out + "/test_export.txt"), "poses 6\n");
  const std::string traj = readFile(r.out + "/trajectory.tum");
  EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), 7);  // header + one line per scan
}

// A filter that rewrites masks (erosion) works on the reader's copy: a mask source that
// keeps its mask finds it unchanged, and a mask handed over whole is not copied.
namespace {

struct MaskLog {
  std::vector<int> first_pixel_seen;        ///< by the filter, before it clears it
  std::vector<const void*> pixels_made;     ///< by the mask source
  std::vector<const void*> pixels_filtered;  ///< by the filter
};

class ListedMasks : public MaskSource {
 public:
  ListedMasks(MaskLog& log, bool keep) : log_(log), keep_(keep) {}
  std::shared_ptr<const PanopticMask> maskFor(const CameraFrame&) override {
    if (keep_ && kept_) return kept_;
    auto m = std::make_shared<PanopticMask>();
    m->segment_ids = cv::Mat(4, 4, CV_32S, cv::Scalar(7));
    m->segments = {{7, 0, false, 1.0f}};
    log_.pixels_made.push_back(m->segment_ids.data);
    if (keep_) kept_ = m;
    return m;
  }

 private:
  MaskLog& log_;
  bool keep_;
  std::shared_ptr<const PanopticMask> kept_;
};

class ClearingFilter : public ProjectionFilter {
 public:
  explicit ClearingFilter(MaskLog& log) : log_(log) {}
  void prepareMask(PanopticMask& mask) override {
    log_.first_pixel_seen.push_back(mask.segment_ids.at<std::int32_t>(0, 0));
    log_.pixels_filtered.push_back(mask.segment_ids.data);
    mask.segment_ids.at<std::int32_t>(0, 0) = 0;
  }
  void filter(const PanopticMask&, ProjectedPoints&) override {}

 private:
  MaskLog& log_;
};

}  // namespace

TEST(Pipeline, FiltersRewriteACopyOfAMaskTheSourceKeeps) {
  for (bool keep : {true, false}) {
    MaskLog log;
    PipelineRun r;
    r.adjust = [&](Pipeline& p) {
      p.masks = std::make_unique<ListedMasks>(log, keep);
      p.filters.clear();
      p.filters.push_back(std::make_unique<ClearingFilter>(log));
    };
    r.go("");
    EXPECT_EQ(r.error, "");
    ASSERT_GE(log.first_pixel_seen.size(), 6u) << keep;
    for (int v : log.first_pixel_seen) EXPECT_EQ(v, 7) << "keep " << keep;  // never a mask a filter already changed
    if (keep) {
      ASSERT_EQ(log.pixels_made.size(), 1u);
      for (const void* p : log.pixels_filtered) EXPECT_NE(p, log.pixels_made.front());
    } else {
      EXPECT_EQ(log.pixels_filtered, log.pixels_made);  // handed over, not copied
    }
  }
}

TEST(Pipeline, BuffersCameraFramesUntilTheScansAroundThemAreProcessed) {
  PipelineRun r;
  r.go("");
  const auto seen = r.lines("seen.txt");
  ASSERT_EQ(seen.size(), 6u);
  for (std::size_t k = 0; k < seen.size(); ++k) {
    std::istringstream in(seen[k]);
    std::string head;
    in >> head;
    const Timestamp scan_begin = kNsPerSecond + static_cast<Timestamp>(k) * 100000000LL;
    std::vector<Timestamp> frames;
    for (Timestamp t; in >> t;) frames.push_back(t);
    // The frame taken mid-scan is there, and so is the next one that arrived after the scan.
    EXPECT_NE(std::find(frames.begin(), frames.end(), scan_begin + 50000000), frames.end()) << seen[k];
    if (k + 1 < seen.size()) {
      EXPECT_NE(std::find(frames.begin(), frames.end(), scan_begin + 150000000), frames.end()) << seen[k];
    }
    for (Timestamp t : frames) {
      EXPECT_GE(t, scan_begin - 100000000);
      EXPECT_LE(t, scan_begin + 99000000 + 100000000);
    }
  }
}

TEST(Pipeline, RestoresTimestampOrderWithinTheReorderWindow) {
  PipelineRun sorted;
  sorted.go("", {"source.swap_pairs=true"});
  EXPECT_EQ(sorted.report["counters"].value("pipeline.events_out_of_order", 0), 0);
  EXPECT_EQ(sorted.result.scans_processed, 6u);
  EXPECT_NE(sorted.lines("odo.log").back().find("imu_ooo 0"), std::string::npos);

  PipelineRun unsorted;
  unsorted.go("run: {reorder_window: 0}\n", {"source.swap_pairs=true"});
  EXPECT_GT(unsorted.report["counters"].value("pipeline.events_out_of_order", 0), 0);
  EXPECT_GT(unsorted.report["counters"].value("pipeline.imu_out_of_order_skipped", 0), 0);
  EXPECT_NE(unsorted.lines("odo.log").back().find("imu_ooo 0"), std::string::npos);  // never passed on
}

TEST(Pipeline, LateScansAreDroppedAndTheRunSaysHowToKeepThem) {
  // Scans 1 and 3 are stored 0.3 s late: past the 0.05 s window, after a later scan.
  PipelineRun narrow;
  narrow.go("", {"source.late_scans_ms=300"});
  EXPECT_EQ(narrow.error, "");
  EXPECT_EQ(narrow.result.scans_processed, 4u);
  const auto& dropped = narrow.report["scans_dropped"];
  EXPECT_EQ(dropped.value("late", 0), 2) << dropped.dump();
  EXPECT_EQ(dropped.value("total", 0), 2) << dropped.dump();
  EXPECT_NEAR(dropped.value("late_by_up_to_s", 0.0), 0.3, 0.011) << dropped.dump();
  EXPECT_DOUBLE_EQ(dropped.value("reorder_window_s", 0.0), 0.05);
  const std::string warnings = narrow.report["warnings"].dump();
  EXPECT_NE(warnings.find("2 of 6 scans did not reach the map: 2 arrived after a later scan (stored up to 0.30 s late, past "
                          "run.reorder_window 0.05 s; --set run.reorder_window=0.3"),
            std::string::npos)
      << warnings;
  // The odometry never saw a scan older than the one before it.
  Timestamp previous = 0;
  for (const auto& line : narrow.lines("odo.log")) {
    std::istringstream in(line);
    std::string word;
    Timestamp stamp = 0;
    in >> word >> stamp;
    EXPECT_GT(stamp, previous) << line;
    previous = stamp;
  }

  // Widened as the warning says, every scan is kept.
  PipelineRun wide;
  wide.go("run: {reorder_window: 0.35}\n", {"source.late_scans_ms=300"});
  EXPECT_EQ(wide.result.scans_processed, 6u);
  EXPECT_EQ(wide.report["scans_dropped"].value("total", -1), 0) << wide.report["scans_dropped"].dump();
  EXPECT_EQ(wide.report["scans_dropped"].count("late"), 0u);
}

TEST(Pipeline, DropsAndCountsNonFinitePoints) {
  PipelineRun r;
  r.go("", {"source.nan_points=3"});
  EXPECT_EQ(r.report["counters"]["pipeline.points_dropped_nonfinite"], 18);
  EXPECT_NE(r.lines("odo.log").front().find("points 50 "), std::string::npos);
}

TEST(Pipeline, NonFiniteImuSamplesAreSkippedAndCountedNeverPassedOn) {
  PipelineRun r;
  r.go("", {"source.nan_imu_every=7"});
  EXPECT_GT(r.report["counters"].value("pipeline.imu_nonfinite_skipped", 0), 5);
  for (const auto& line : r.lines("odo.log")) EXPECT_NE(line.find("imu_nonfinite 0"), std::string::npos) << line;
  EXPECT_EQ(r.result.scans_processed, 6u);
  EXPECT_NE(r.report["warnings"].dump().find("NaN or infinite rates"), std::string::npos) << r.report["warnings"].dump();
  // And a non-finite pose, whatever the odometry's reason, reaches neither map nor trajectory.
  PipelineRun p;
  p.go("", {"odometry.nan_pose_at_scan=3"});
  EXPECT_EQ(p.report["counters"].value("odometry.scans_with_nonfinite_pose_skipped", 0), 1);
  EXPECT_EQ(p.result.scans_processed, 5u);
  const std::string trajectory = readFile(p.out + "/trajectory.tum");
  EXPECT_EQ(trajectory.find("nan"), std::string::npos) << trajectory;
}

TEST(Pipeline, InterruptFinishesTheScanAndExportsWhatExists) {
  std::atomic<bool> stop{false};
  std::thread trigger([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop = true;
  });
  PipelineRun r;
  r.go("", {"source.scans=200", "source.sleep_ms=20"}, &stop);
  trigger.join();
  EXPECT_TRUE(r.result.interrupted);
  EXPECT_GT(r.result.scans_processed, 0u);
  EXPECT_LT(r.result.scans_processed, 200u);
  // Every scan that was processed reached the exporters; nothing half-done was lost.
  EXPECT_EQ(readFile(r.out + "/test_export.txt"), "poses " + std::to_string(r.result.scans_processed) + "\n");
  EXPECT_TRUE(r.report["interrupted"].get<bool>());
  EXPECT_TRUE(r.report["partial"].get<bool>());
}

TEST(Pipeline, ReaderFailureStillExportsAndIsReported) {
  PipelineRun r;
  r.go("", {"source.fail_at_scan=3"});
  EXPECT_NE(r.error.find("simulated unreadable message at scan 3"), std::string::npos) << r.error;
  EXPECT_EQ(readFile(r.out + "/test_export.txt"), "poses 3\n");
  EXPECT_TRUE(r.report["failed"].get<bool>());
  EXPECT_TRUE(r.report["partial"].get<bool>());  // the outputs hold scans 0-2 only
}

TEST(Pipeline, AFailedExporterCostsNeitherTheOthersNorTheTrajectory) {
  // The exporters write side by side (or one after another without run.overlap_stages):
  // the first one failing must not keep the second from writing, nor the trajectory.
  for (const char* overlap : {"true", "false"}) {
    PipelineRun r;
    r.go("", {"exporters.0.fail=true", "exporters+={plugin: test_exporter, file: second.txt}", std::string("run.overlap_stages=") + overlap});
    EXPECT_NE(r.error.find("simulated failed export"), std::string::npos) << overlap << ": " << r.error;
    EXPECT_EQ(readFile(r.out + "/second.txt"), "poses 6\n") << overlap;
    const std::string traj = readFile(r.out + "/trajectory.tum");
    EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), 7) << overlap;
    EXPECT_TRUE(r.report["failed"].get<bool>()) << overlap;
  }
}
