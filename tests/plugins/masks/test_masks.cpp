// Mask sources: the simulator's COCO panoptic masks read back as written, and every bad
// input handled as documented.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "semesh/calibration.hpp"
#include "sim_recording.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::test;
namespace fs = boost::filesystem;

namespace {

Calibration oneCamera(int w, int h) {
  Calibration c;
  CameraCalibration cam;
  cam.name = "cam0";
  cam.intrinsics.width = w;
  cam.intrinsics.height = h;
  cam.intrinsics.fx = cam.intrinsics.fy = 100;
  c.cameras.push_back(cam);
  return c;
}

CameraFrame frameAt(Timestamp t) {
  CameraFrame f;
  f.stamp = t;
  return f;
}

/// A 4x3 panoptic mask: left half segment 1, right half segment 2 (or `other` ids).
void writeCoco(const std::string& dir, Timestamp stamp, const nlohmann::json& segments, int right_id = 2) {
  fs::create_directories(dir);
  cv::Mat png(3, 4, CV_8UC3, cv::Scalar(0, 0, 1));  // B, G, R: id 1
  for (int v = 0; v < 3; ++v)
    for (int u = 2; u < 4; ++u) png.at<cv::Vec3b>(v, u) = cv::Vec3b(0, static_cast<std::uint8_t>(right_id >> 8), static_cast<std::uint8_t>(right_id & 255));
  cv::imwrite(dir + "/" + std::to_string(stamp) + ".png", png);
  std::ofstream(dir + "/" + std::to_string(stamp) + ".json") << nlohmann::json{{"segments_info", segments}}.dump();
}

}  // namespace

TEST(CocoPanoptic, ReadsTheSimulatorsMasksExactly) {
  const auto& rec = smallRecording();
  const Calibration calib = loadCalibration(rec.file("camchain.yaml"), rec.file("lidar_imu.yaml"));
  auto masks = makeStage<MaskSource>(StageKind::MaskSource, "coco_panoptic", "{path: " + rec.file("masks_gt") + "}", calib);
  RunReport report;
  masks->start(report);
  // Recompute the first frame's ground truth in memory and compare pixel by pixel.
  const sim::SimOptions& o = rec.options;
  const sim::SimWorld world(o);
  sim::CameraOptions co = o.camera;
  co.T_C_I = sim::simCameraExtrinsic(0);
  const sim::RenderedFrame truth =
      sim::CameraSim(co).render(world.caster, world.scene, ClassTable::ade20k(), world.trajectory, co.phase_s, o.epoch);
  const auto mask = masks->maskFor(frameAt(truth.stamp + 1000));  // within tolerance
  ASSERT_NE(mask, nullptr);
  EXPECT_EQ(cv::norm(mask->segment_ids, truth.segments, cv::NORM_INF), 0.0);
  ASSERT_EQ(mask->segments.size(), truth.segments_info.size());
  for (std::size_t i = 0; i < truth.segments_info.size(); ++i) {
    EXPECT_EQ(mask->segments[i].id, truth.segments_info[i].id);
    EXPECT_EQ(mask->segments[i].category_id, truth.segments_info[i].category_id);
    EXPECT_EQ(mask->segments[i].is_thing, truth.segments_info[i].is_thing);
  }
  EXPECT_EQ(masks->maskFor(frameAt(truth.stamp + 50000000)), nullptr);  // 50 ms away: no mask
}

TEST(CocoPanoptic, UnlistedSegmentsAreVoidAndCounted) {
  TempDir d;
  writeCoco(d.file("m"), 100, {{{"id", 1}, {"category_id", 0}, {"isthing", 0}, {"score", 0.9}}});
  auto masks = makeStage<MaskSource>(StageKind::MaskSource, "coco_panoptic", "{path: " + d.file("m") + "}", oneCamera(4, 3));
  RunReport report;
  masks->start(report);
  const auto m = masks->maskFor(frameAt(100));
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(0, 0), 1);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(0, 3), 0);  // id 2 is not in the JSON
  EXPECT_EQ(report.counter("masks.pixels_with_unlisted_segment"), 6);
  EXPECT_FLOAT_EQ(m->segments[0].score, 0.9f);
}

TEST(CocoPanoptic, BadInputIsNamed) {
  TempDir d;
  auto expectError = [&](const std::string& dir, const Calibration& calib, const std::string& part) {
    try {
      auto masks = makeStage<MaskSource>(StageKind::MaskSource, "coco_panoptic", "{path: " + dir + "}", calib);
      RunReport r;
      masks->start(r);
      masks->maskFor(frameAt(100));
      ADD_FAILURE() << "no error, expected " << part;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  writeCoco(d.file("size"), 100, {{{"id", 1}, {"category_id", 0}}});
  expectError(d.file("size"), oneCamera(640, 480), "mask is 4x3 but camera 0 is 640x480");
  writeCoco(d.file("nojson"), 100, nlohmann::json::array());
  fs::remove(d.file("nojson/100.json"));
  expectError(d.file("nojson"), oneCamera(4, 3), "100.json: error: the mask's segments file is missing");
  writeCoco(d.file("badcat"), 100, {{{"id", 1}, {"category_id", 4000}}});
  expectError(d.file("badcat"), oneCamera(4, 3), "category_id 4000 is not in the class table");
  writeCoco(d.file("names"), 100, {{{"id", 1}, {"category_id", 0}}});
  writeFile(d.file("names/categories.json"), R"([{"id": 0, "name": "person", "isthing": 1}])");
  expectError(d.file("names"), oneCamera(4, 3), "category 0 is 'person' but the class table (ade20k) calls it 'wall'");
  fs::create_directories(d.file("empty"));
  expectError(d.file("empty"), oneCamera(4, 3), "no <stamp>.png masks");
}

TEST(LabelImage, ClassAndInstanceImagesBecomeSegments) {
  TempDir d;
  fs::create_directories(d.file("cls"));
  fs::create_directories(d.file("ins"));
  cv::Mat cls(2, 3, CV_16U, cv::Scalar(43));  // id_offset 1: class 42 (column)
  cls.at<std::uint16_t>(0, 0) = 0;            // void
  cv::Mat ins(2, 3, CV_8U, cv::Scalar(1));
  ins.at<std::uint8_t>(1, 2) = 2;
  cv::imwrite(d.file("cls/5.0.png"), cls);
  cv::imwrite(d.file("ins/5.0.png"), ins);
  auto masks = makeStage<MaskSource>(StageKind::MaskSource, "label_image",
                                     "{path: " + d.file("cls") + ", instance_path: " + d.file("ins") + ", id_offset: 1, void_value: 0}",
                                     oneCamera(3, 2));
  RunReport r;
  masks->start(r);
  const auto m = masks->maskFor(frameAt(5 * kNsPerSecond));
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(0, 0), 0);
  ASSERT_EQ(m->segments.size(), 2u);  // (42, 1) and (42, 2)
  EXPECT_EQ(m->segments[0].category_id, 42u);
  EXPECT_NE(m->segment_ids.at<std::int32_t>(1, 2), m->segment_ids.at<std::int32_t>(0, 1));
  EXPECT_EQ(masks->maskFor(frameAt(6 * kNsPerSecond)), nullptr);
}
