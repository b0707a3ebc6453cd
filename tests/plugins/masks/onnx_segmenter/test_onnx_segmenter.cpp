// The onnx_segmenter mask source: exact decoding on hand-made networks whose outputs are
// known (tests/data/onnx, made by tools/segmodel/make_test_models.py), every start-up
// error, and the shipped stand-in model on a hall it never saw in training.
#include <cstdio>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semesh/calibration.hpp"
#include "sim_recording.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

const std::string kModels = std::string(SEMESH_SOURCE_DIR) + "/tests/data/onnx/";
// The test networks take 80x60 RGB in [0, 1]: scale 1/255, no mean, unit std.
const std::string kPlain = "input_size: [80, 60], scale: 0.00392156862745098, mean: [0, 0, 0], std: [1, 1, 1]";

std::unique_ptr<MaskSource> segmenter(const std::string& model, const std::string& extra = "",
                                      const ClassTable& classes = ClassTable::ade20k()) {
  return makeStage<MaskSource>(StageKind::MaskSource, "onnx_segmenter",
                               "{model: " + kModels + model + ", " + kPlain + (extra.empty() ? "" : ", " + extra) + "}",
                               Calibration{}, classes);
}

/// Error text of building the stage, "" when it builds.
std::string startupError(const std::string& yaml) {
  try {
    makeStage<MaskSource>(StageKind::MaskSource, "onnx_segmenter", yaml);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

CameraFrame frameOf(const cv::Mat& bgr) {
  CameraFrame f;
  f.stamp = 42;
  f.image = bgr;
  return f;
}

/// 160x120 BGR: red background, a green band at the bottom, two separate blue squares.
/// Edges on multiples of 4 pixels, so they survive 160 -> 80 -> 40 and back exactly.
cv::Mat threeColourScene() {
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(0, 0, 255));
  img(cv::Rect(0, 96, 160, 24)).setTo(cv::Scalar(0, 255, 0));
  img(cv::Rect(16, 16, 32, 32)).setTo(cv::Scalar(255, 0, 0));
  img(cv::Rect(96, 24, 40, 40)).setTo(cv::Scalar(255, 0, 0));
  return img;
}

std::uint32_t classAt(const PanopticMask& m, int u, int v) {
  const auto* s = m.find(static_cast<std::uint32_t>(m.segment_ids.at<std::int32_t>(v, u)));
  return s ? s->category_id : 9999u;
}

}  // namespace

TEST(OnnxSegmenter, LogitsBecomeClassesConfidenceAndConnectedComponentInstances) {
  // Channels: red -> wall (0, stuff), green -> floor (3, stuff), blue -> column (42, thing).
  auto masks = segmenter("dominant_colour.onnx", "class_ids: [0, 3, 42]");
  RunReport report;
  masks->start(report);
  const auto m = masks->maskFor(frameOf(threeColourScene()));
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->stamp, 42);
  ASSERT_EQ(m->segment_ids.size(), cv::Size(160, 120));  // the camera's size, not the network's
  ASSERT_EQ(m->confidence.size(), cv::Size(160, 120));
  std::map<std::uint32_t, int> per_class;
  for (const auto& s : m->segments) {
    ++per_class[s.category_id];
    EXPECT_GT(s.score, 0.999f) << "class " << s.category_id;  // softmax of (20, 0, 0)
    EXPECT_EQ(s.is_thing, s.category_id == 42u);
  }
  EXPECT_EQ(per_class, (std::map<std::uint32_t, int>{{0u, 1}, {3u, 1}, {42u, 2}}));  // two squares, two instances
  // Every pixel has the class of its colour.
  const cv::Mat img = threeColourScene();
  int wrong = 0;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const cv::Vec3b p = img.at<cv::Vec3b>(v, u);
      const std::uint32_t expected = p[2] ? 0u : p[1] ? 3u : 42u;
      wrong += classAt(*m, u, v) != expected;
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_NE(m->segment_ids.at<std::int32_t>(30, 30), m->segment_ids.at<std::int32_t>(40, 110));  // the two squares
  masks->finish();
  EXPECT_EQ(report.counter("masks.model_frames"), 1);
  EXPECT_GT(report.stageTime("masks.model_inference"), 0.0);
  EXPECT_EQ(report.toJson()["sections"]["mask_model"]["frames"].get<int>(), 1);
}

TEST(OnnxSegmenter, ProbabilityOutputsDecodeTheSame) {
  auto logits = segmenter("dominant_colour.onnx", "class_ids: [0, 3, 42]");
  auto probs = segmenter("dominant_colour_probabilities.onnx", "class_ids: [0, 3, 42], output_decoding: probabilities");
  const auto a = logits->maskFor(frameOf(threeColourScene()));
  const auto b = probs->maskFor(frameOf(threeColourScene()));
  ASSERT_TRUE(a && b);
  EXPECT_EQ(cv::countNonZero(a->segment_ids != b->segment_ids), 0);
  ASSERT_EQ(a->segments.size(), b->segments.size());
  for (std::size_t i = 0; i < a->segments.size(); ++i) {
    EXPECT_EQ(a->segments[i].category_id, b->segments[i].category_id);
    EXPECT_NEAR(a->segments[i].score, b->segments[i].score, 1e-4);
  }
}

TEST(OnnxSegmenter, AnInstanceHeadSplitsOneClassIntoItsInstances) {
  // All red: one class. The instance head outputs 4 R: 4 on the bright half, 2 on the dim.
  cv::Mat img(60, 80, CV_8UC3, cv::Scalar(0, 0, 255));
  img(cv::Rect(40, 0, 40, 60)).setTo(cv::Scalar(0, 0, 128));
  auto masks = segmenter("dominant_colour_instances.onnx", "class_ids: [42, 3, 0], instance_output: instances");
  const auto m = masks->maskFor(frameOf(img));
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->segments.size(), 2u);
  for (const auto& s : m->segments) {
    EXPECT_EQ(s.category_id, 42u);
    EXPECT_TRUE(s.is_thing);
  }
  EXPECT_NE(m->segment_ids.at<std::int32_t>(30, 10), m->segment_ids.at<std::int32_t>(30, 70));
  // Without the head, the same frame is one connected component.
  auto without = segmenter("dominant_colour_instances.onnx", "class_ids: [42, 3, 0], class_output: class_logits");
  EXPECT_EQ(without->maskFor(frameOf(img))->segments.size(), 1u);
}

TEST(OnnxSegmenter, UnsureAndSmallRegionsStayUnlabelled) {
  // Yellow (R = G): the two top scores tie, confidence 0.5.
  cv::Mat img(60, 80, CV_8UC3, cv::Scalar(0, 0, 255));
  img(cv::Rect(0, 0, 40, 60)).setTo(cv::Scalar(0, 255, 255));
  img(cv::Rect(60, 20, 4, 4)).setTo(cv::Scalar(255, 0, 0));  // a 4x4 blue speck
  auto masks = segmenter("dominant_colour.onnx", "class_ids: [0, 3, 42], min_confidence: 0.6, min_segment_pixels: 50");
  const auto m = masks->maskFor(frameOf(img));
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(30, 10), 0);  // unsure: void
  EXPECT_NEAR(m->confidence.at<float>(30, 10), 0.5f, 0.01f);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(21, 61), 0);  // 16 pixels < 50: void
  EXPECT_EQ(classAt(*m, 70, 50), 0u);                       // the red rest: wall
  ASSERT_EQ(m->segments.size(), 1u);
}

TEST(OnnxSegmenter, MonochromeAndEmptyFrames) {
  auto masks = segmenter("dominant_colour.onnx", "class_ids: [0, 3, 42]");
  RunReport report;
  masks->start(report);
  const auto m = masks->maskFor(frameOf(cv::Mat(60, 80, CV_8UC1, cv::Scalar(200))));
  ASSERT_NE(m, nullptr);  // grey: all scores equal, but a mask of the frame's size
  EXPECT_EQ(m->segment_ids.size(), cv::Size(80, 60));
  EXPECT_EQ(masks->maskFor(frameOf(cv::Mat())), nullptr);
  EXPECT_EQ(report.counter("masks.model_empty_images"), 1);
}

TEST(OnnxSegmenter, BadModelsAndDeclarationsFailAtStartUp) {
  TempDir d;
  writeFile(d.file("model.onnx"), "this is not a network\n");
  const std::string base = kPlain + ", class_ids: [0, 3, 42]";
  auto has = [](const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; };

  std::string e = startupError("{model: " + d.file("missing.onnx") + ", " + base + "}");
  EXPECT_TRUE(has(e, "missing.onnx") && has(e, "does not exist")) << e;
  e = startupError("{model: " + d.file("model.onnx") + ", " + base + "}");
  EXPECT_TRUE(has(e, "model.onnx") && has(e, "not an ONNX model")) << e;
  // A file that starts like ONNX but is cut short.
  const std::string real = readFile(kModels + "dominant_colour_instances.onnx");
  writeFile(d.file("cut.onnx"), real.substr(0, real.size() / 2));
  e = startupError("{model: " + d.file("cut.onnx") + ", " + base + "}");
  EXPECT_TRUE(has(e, "cut.onnx")) << e;

  // Output shape against the declared decoding: per-class scores declared as a class map.
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + base + ", output_decoding: class_map}");
  EXPECT_TRUE(has(e, "class_map") && has(e, "1x3x30x40") && has(e, "output_decoding")) << e;
  // Class count: two declared, three scored; none declared and the 150-class ADE20K table.
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + kPlain + ", class_ids: [0, 3]}");
  EXPECT_TRUE(has(e, "3 classes") && has(e, "2 are declared") && has(e, "class_ids")) << e;
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + kPlain + "}");
  EXPECT_TRUE(has(e, "150") && has(e, "ade20k") && has(e, "class_ids")) << e;
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + kPlain + ", class_ids: [0, 3, 4000]}");
  EXPECT_TRUE(has(e, "4000") && has(e, "not in the class table")) << e;
  // Outputs by name.
  e = startupError("{model: " + kModels + "dominant_colour_instances.onnx, " + base + "}");
  EXPECT_TRUE(has(e, "several outputs") && has(e, "class_logits") && has(e, "instances")) << e;
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + base + ", instance_output: panoptic}");
  EXPECT_TRUE(has(e, "no output 'panoptic'") && has(e, "class_logits") && has(e, "instance_output")) << e;
  e = startupError("{model: " + kModels + "dominant_colour_instances.onnx, " + base + ", class_output: instances}");
  EXPECT_TRUE(has(e, "1x1x30x40")) << e;  // one channel where three were declared
  // Preprocessing declarations.
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + base + ", std: [1, 0, 1]}");
  EXPECT_TRUE(has(e, "std") && has(e, "positive")) << e;
  e = startupError("{model: " + kModels + "dominant_colour.onnx, " + base + ", mean: [0, 0]}");
  EXPECT_TRUE(has(e, "mean")) << e;
}

TEST(OnnxSegmenter, DamagedModelFilesFailWithAnErrorNotACrash) {
  // Seeded damage to the shipped model: bytes overwritten, the file cut, a chunk removed.
  // Each either still loads or fails with a semesh error naming the file.
  const std::string model = std::string(SEMESH_SOURCE_DIR) + "/models/sim_hall_segmenter.onnx";
  const std::string original = readFile(model);
  ASSERT_GT(original.size(), 1000u);
  TempDir d;
  std::mt19937 rng(20261213);
  int loaded = 0, refused = 0;
  for (int k = 0; k < 60; ++k) {
    std::string bytes = original;
    auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
    if (k % 3 == 0)
      for (int f = 0; f < 1 + static_cast<int>(pick(16)); ++f) bytes[pick(bytes.size())] = static_cast<char>(rng() & 0xFF);
    else if (k % 3 == 1)
      bytes.resize(1 + pick(bytes.size() - 1));
    else
      bytes.erase(pick(bytes.size() - 1), 1 + pick(2000));
    const std::string file = d.file("damaged" + std::to_string(k) + ".onnx");
    writeFile(file, bytes);
    try {
      makeStage<MaskSource>(StageKind::MaskSource, "onnx_segmenter", "{model: " + file + ", class_ids: [0, 3, 5, 8, 38, 42, 53, 69]}");
      ++loaded;
    } catch (const Error& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(loaded + refused, 60);
  EXPECT_GT(refused, 30);
}

TEST(OnnxSegmenter, ShippedModelLabelsAHallItNeverSaw) {
  // The stand-in model was trained on other seeds' halls; this is seed 3's, rendered at
  // the demo camera's 640x480 by a forward and a sideways camera (which sees the stairs)
  // and sent through JPEG like the bag's images.
  const ClassTable classes = ClassTable::ade20k();
  sim::SimOptions o = smallSimOptions("");
  const sim::SimWorld world(o);
  auto masks = makeStage<MaskSource>(StageKind::MaskSource, "onnx_segmenter",
                                     "{model: " + std::string(SEMESH_SOURCE_DIR) + "/models/sim_hall_segmenter.onnx, " +
                                         "class_ids: [0, 3, 5, 8, 38, 42, 53, 69]}");
  std::size_t right = 0, total = 0;
  std::map<std::uint32_t, std::array<std::size_t, 3>> per_class;  // tp, predicted, true
  for (int cam = 0; cam < 2; ++cam) {
    sim::CameraOptions co;  // the default camera: 640x480, as in the demo
    co.T_C_I = sim::simCameraExtrinsic(cam);
    const sim::CameraSim camera(co);
    for (double t : {0.2, 0.9, 1.6}) {
      const sim::RenderedFrame truth = camera.render(world.caster, world.scene, classes, world.trajectory, t, o.epoch);
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", truth.image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 92});
      const auto m = masks->maskFor(frameOf(cv::imdecode(jpeg, cv::IMREAD_COLOR)));
      ASSERT_NE(m, nullptr);
      for (int v = 0; v < truth.segments.rows; ++v)
        for (int u = 0; u < truth.segments.cols; ++u) {
          const auto id = static_cast<std::uint32_t>(truth.segments.at<std::int32_t>(v, u));
          if (id == 0) continue;
          const std::uint32_t want = truth.segments_info[id - 1].category_id, got = classAt(*m, u, v);
          ++total;
          right += want == got;
          ++per_class[want][2];
          ++per_class[got][1];
          if (want == got) ++per_class[want][0];
        }
    }
  }
  const double accuracy = static_cast<double>(right) / static_cast<double>(total);
  RecordProperty("pixel_accuracy", std::to_string(accuracy));
  std::printf("shipped model on seed 3's hall, two cameras: pixel accuracy %.4f\n", accuracy);
  EXPECT_GT(accuracy, 0.9);
  for (const auto& [cls, c] : per_class) {
    if (c[2] < 5000) continue;  // thin or rare in these frames: too few pixels to judge
    const double iou = static_cast<double>(c[0]) / static_cast<double>(c[1] + c[2] - c[0]);
    std::printf("  %-10s IoU %.4f (%zu pixels)\n", classes.nameOf(static_cast<std::uint16_t>(cls)).c_str(), iou, c[2]);
    // Every class the hall shows in quantity is learnt (a class left out of training, as
    // the stairs once were, scores 0; the thin railing, a few output pixels wide, ~0.48);
    // wall and floor, most of the mesh, nearly exactly.
    EXPECT_GT(iou, cls == 0u || cls == 3u ? 0.85 : 0.4) << classes.nameOf(static_cast<std::uint16_t>(cls));
  }
}
