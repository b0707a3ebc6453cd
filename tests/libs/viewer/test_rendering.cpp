// Off-screen rendering under Xvfb: where the class colours land, every colouring mode,
// side-by-side panels, the `semesh view` command and the live viewer in a run.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "semesh/viewer/display.hpp"
#include "vtk_viewer_testing.hpp"
#include "semesh/viewer/panel_window.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "sim_recording.hpp"
#include "test_support.hpp"

using namespace semesh;
using namespace semesh::view;
using semesh::test::TempDir;

namespace {

/// One X display for the whole test program: $DISPLAY, else a private Xvfb.
const Display& display() {
  static const std::unique_ptr<Display> d = Display::acquire("the rendering tests", true);
  return *d;
}

/// A flat 2 x 1 m grid in z = 0 (x in [-1, 1]); class `left` for x < 0, `right` beyond,
/// instance 1 / 2, s_sem rising with x, s_geom with y.
ViewData twoClassPlane(std::uint16_t left, std::uint16_t right) {
  ViewData d;
  d.source = "plane";
  const int nx = 40, ny = 20;
  auto& label = d.properties["label"];
  auto& instance = d.properties["instance"];
  auto& s_sem = d.properties["s_sem"];
  auto& s_geom = d.properties["s_geom"];
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const float x = -1.0f + 2.0f * i / nx, y = -0.5f + 1.0f * j / ny;
      d.points.emplace_back(x, y, 0.0f);
      d.rgb.push_back({{static_cast<std::uint8_t>(i * 6), 100, 200}});
      label.push_back(x < 0 ? left : right);
      instance.push_back(x < 0 ? 1 : 2);
      s_sem.push_back((x + 1) / 2);
      s_geom.push_back(y + 0.5f);
    }
  // Cells wholly on one side: split at x = 0 exactly (i = nx / 2 is the seam column,
  // whose vertices belong to the right; the picture is sampled away from it).
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const auto a = static_cast<std::uint32_t>(j * (nx + 1) + i), b = a + 1, c = a + static_cast<std::uint32_t>(nx + 1), e = c + 1;
      d.triangles.push_back({{a, b, e}});
      d.triangles.push_back({{a, e, c}});
    }
  return d;
}

int distance(const cv::Vec3b& bgr, const Rgb& rgb) {
  return std::abs(bgr[2] - rgb[0]) + std::abs(bgr[1] - rgb[1]) + std::abs(bgr[0] - rgb[2]);
}

cv::Mat render(std::vector<Panel> panels, PanelOptions o, const TempDir& dir, const std::string& name) {
  (void)display();
  o.width = 400 * static_cast<int>(panels.size());
  o.height = 200;
  o.camera = CameraPreset::Top;
  o.legend = false;
  renderToPng(std::move(panels), o, dir.file(name));
  cv::Mat img = cv::imread(dir.file(name), cv::IMREAD_COLOR);
  EXPECT_EQ(img.cols, o.width);
  EXPECT_EQ(img.rows, o.height);
  return img;
}

}  // namespace

TEST(Rendering, ATopViewOfATwoClassMeshShowsEachClassOnItsSide) {
  TempDir dir;
  const ClassTable ade = ClassTable::ade20k();
  PanelOptions o;
  o.colour.classes = &ade;
  const cv::Mat img = render({Panel{twoClassPlane(0, 3), "two classes"}}, o, dir, "two.png");
  ASSERT_FALSE(img.empty());
  const Rgb wall = ade.colourOf(0), floor = ade.colourOf(3);
  int left_ok = 0, right_ok = 0, samples = 0;
  for (int y = 70; y <= 130; y += 10)
    for (int dx = 40; dx <= 140; dx += 20) {
      ++samples;
      const cv::Vec3b l = img.at<cv::Vec3b>(y, 200 - dx), r = img.at<cv::Vec3b>(y, 200 + dx);
      left_ok += distance(l, wall) < distance(l, floor) && distance(l, wall) < 90;
      right_ok += distance(r, floor) < distance(r, wall) && distance(r, floor) < 90;
    }
  EXPECT_EQ(left_ok, samples) << "left half should be the wall colour";
  EXPECT_EQ(right_ok, samples) << "right half should be the floor colour";
  const cv::Vec3b corner = img.at<cv::Vec3b>(195, 5);  // outside the plane: background
  EXPECT_LT(corner[0] + corner[1] + corner[2], 3 * 50);
}

TEST(Rendering, EveryColouringModeRenders) {
  TempDir dir;
  std::vector<cv::Vec3b> centres;
  for (const std::string& mode : colourModes()) {
    if (mode == "error") continue;  // needs a distance property: below
    PanelOptions o;
    o.colour.mode = mode;
    const cv::Mat img = render({Panel{twoClassPlane(0, 3), mode}}, o, dir, mode + ".png");
    ASSERT_FALSE(img.empty()) << mode;
    const cv::Vec3b c = img.at<cv::Vec3b>(100, 120);
    EXPECT_GT(c[0] + c[1] + c[2], 60) << mode << " drew nothing at the centre";
    centres.push_back(c);
  }
  ViewData errors = twoClassPlane(0, 3);
  errors.properties["distance"] = errors.properties["s_sem"];
  PanelOptions o;
  o.colour.mode = "error";
  const cv::Mat e = render({Panel{errors, "error"}}, o, dir, "error.png");
  ASSERT_FALSE(e.empty());
  // The left end (small error) is blue, the right end (large) red.
  const cv::Vec3b lo = e.at<cv::Vec3b>(100, 30), hi = e.at<cv::Vec3b>(100, 370);
  EXPECT_GT(lo[0], lo[2]);
  EXPECT_GT(hi[2], hi[0]);
  std::set<std::tuple<int, int, int>> distinct;
  for (const auto& c : centres) distinct.insert({c[0] / 16, c[1] / 16, c[2] / 16});
  EXPECT_GE(distinct.size(), 4u) << "the modes should not all look alike";
}

TEST(Rendering, ComparePanelsSideBySide) {
  TempDir dir;
  const ClassTable ade = ClassTable::ade20k();
  PanelOptions o;
  o.colour.classes = &ade;
  const cv::Mat img = render({Panel{twoClassPlane(0, 0), "a"}, Panel{twoClassPlane(3, 3), "b"}}, o, dir, "cmp.png");
  ASSERT_FALSE(img.empty());
  const cv::Vec3b a = img.at<cv::Vec3b>(100, 200), b = img.at<cv::Vec3b>(100, 600);
  EXPECT_LT(distance(a, ade.colourOf(0)), distance(a, ade.colourOf(3)));
  EXPECT_LT(distance(b, ade.colourOf(3)), distance(b, ade.colourOf(0)));
}

namespace {

/// A closed 2 x 2 x 3 m room: floor (class 3) at z = 0, ceiling (class 5) at z = 3, walls
/// (class 0); each face with vertices of its own so that its colour is its class's.
ViewData boxRoom() {
  ViewData d;
  d.source = "room";
  auto& label = d.properties["label"];
  auto face = [&](std::array<Eigen::Vector3f, 4> c, std::uint16_t cls) {
    const auto base = static_cast<std::uint32_t>(d.points.size());
    for (const auto& p : c) {
      d.points.push_back(p);
      d.rgb.push_back({{128, 128, 128}});
      label.push_back(cls);
    }
    d.triangles.push_back({{base, base + 1, base + 2}});
    d.triangles.push_back({{base, base + 2, base + 3}});
  };
  using V = Eigen::Vector3f;
  face({V(-1, -1, 0), V(1, -1, 0), V(1, 1, 0), V(-1, 1, 0)}, 3);
  face({V(-1, -1, 3), V(1, -1, 3), V(1, 1, 3), V(-1, 1, 3)}, 5);
  face({V(-1, -1, 0), V(1, -1, 0), V(1, -1, 3), V(-1, -1, 3)}, 0);
  face({V(-1, 1, 0), V(1, 1, 0), V(1, 1, 3), V(-1, 1, 3)}, 0);
  face({V(-1, -1, 0), V(-1, 1, 0), V(-1, 1, 3), V(-1, -1, 3)}, 0);
  face({V(1, -1, 0), V(1, 1, 0), V(1, 1, 3), V(1, -1, 3)}, 0);
  return d;
}

}  // namespace

TEST(Rendering, TheCeilingCutShowsTheRoomFromInside) {
  TempDir dir;
  (void)display();
  const ClassTable ade = ClassTable::ade20k();
  PanelOptions o;
  o.colour.classes = &ade;
  o.camera = CameraPreset::Top;
  o.legend = false;
  o.width = o.height = 200;
  renderToPng({Panel{boxRoom(), "closed"}}, o, dir.file("closed.png"));
  o.cut_ceiling = true;
  renderToPng({Panel{boxRoom(), "cut"}}, o, dir.file("cut.png"));
  const cv::Mat closed = cv::imread(dir.file("closed.png")), cut = cv::imread(dir.file("cut.png"));
  ASSERT_FALSE(closed.empty());
  ASSERT_FALSE(cut.empty());
  const Rgb ceiling = ade.colourOf(5), floor = ade.colourOf(3);
  const cv::Vec3b from_above = closed.at<cv::Vec3b>(100, 100), inside = cut.at<cv::Vec3b>(100, 100);
  EXPECT_LT(distance(from_above, ceiling), distance(from_above, floor)) << "without the cut the ceiling is what is seen";
  EXPECT_LT(distance(inside, floor), distance(inside, ceiling)) << "with the cut the floor is seen through the open top";
  EXPECT_LT(distance(inside, floor), 90);
}

TEST(Rendering, LegendsHaveAStripOfTheirOwn) {
  TempDir dir;
  (void)display();
  const ClassTable ade = ClassTable::ade20k();
  PanelOptions o;
  o.colour.classes = &ade;
  o.camera = CameraPreset::Top;
  o.width = 800;
  o.height = 200;
  // Two panels, each a floor plane that would reach across the whole panel.
  renderToPng({Panel{twoClassPlane(3, 3), "a"}, Panel{twoClassPlane(3, 3), "b"}}, o, dir.file("legend.png"));
  const cv::Mat img = cv::imread(dir.file("legend.png"));
  ASSERT_FALSE(img.empty());
  const Rgb floor = ade.colourOf(3);
  for (int panel = 0; panel < 2; ++panel) {
    const int x1 = 400 * (panel + 1), strip = x1 - static_cast<int>(kLegendStrip * 400);
    const cv::Vec3b centre = img.at<cv::Vec3b>(100, (400 * panel + strip) / 2);
    EXPECT_LT(distance(centre, floor), 90) << "panel " << panel << " shows its mesh";
    // Below the legend's one row, the strip is its background: no mesh reaches into it.
    int mesh_pixels = 0;
    for (int y = 60; y < 200; ++y)
      for (int x = strip + 1; x < x1; ++x) mesh_pixels += distance(img.at<cv::Vec3b>(y, x), floor) < 90;
    EXPECT_EQ(mesh_pixels, 0) << "panel " << panel;
  }
}

TEST(ViewCommand, WritesAScreenshotAndNamesAMissingProperty) {
  TempDir dir;
  SemanticMesh m;
  const ViewData plane = twoClassPlane(0, 3);
  for (std::size_t i = 0; i < plane.points.size(); ++i) {
    MeshVertex v{};
    v.x = plane.points[i].x();
    v.y = plane.points[i].y();
    v.z = 0;
    v.label = static_cast<std::uint16_t>(plane.properties.at("label")[i]);
    m.vertices.push_back(v);
  }
  m.faces = plane.triangles;
  m.face_label.assign(m.faces.size(), 0);
  m.face_instance.assign(m.faces.size(), 0);
  writeSemanticMeshPly(dir.file("m.ply"), m);
  // A PLY without s_geom: only x y z and a label.
  semesh::test::writeFile(dir.file("bare.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                                "property ushort label\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                                "0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n");
  const std::string cli = std::string("'") + SEMESH_CLI + "' view ";
  // Without $DISPLAY the command starts its own Xvfb.
  const auto ok = semesh::test::runCommand("env -u DISPLAY " + cli + dir.file("m.ply") + " --screenshot " + dir.file("shot.png") +
                                           " --camera iso --size 320x240");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const cv::Mat shot = cv::imread(dir.file("shot.png"));
  EXPECT_EQ(shot.cols, 320);
  EXPECT_EQ(shot.rows, 240);
  const auto cmp = semesh::test::runCommand(cli + "--compare " + dir.file("m.ply") + " " + dir.file("bare.ply") + " --screenshot " +
                                            dir.file("cmp.png") + " --camera top");
  EXPECT_EQ(cmp.exit_code, 0) << cmp.output;
  // A cloud without labels and no --color: shown by height, and said so.
  semesh::test::writeFile(dir.file("scan.pcd"), "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
                                                "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 0\n1 0 0\n0 1 1\n");
  const auto plain = semesh::test::runCommand(cli + dir.file("scan.pcd") + " --screenshot " + dir.file("scan.png"));
  EXPECT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_NE(plain.output.find("scan.pcd has no per-vertex 'label': coloured by height"), std::string::npos) << plain.output;
  EXPECT_TRUE(boost::filesystem::exists(dir.file("scan.png")));
  const auto asked = semesh::test::runCommand(cli + dir.file("scan.pcd") + " --color label --screenshot " + dir.file("scan2.png"));
  EXPECT_NE(asked.exit_code, 0) << asked.output;  // asked for by name: refused, naming the file
  EXPECT_NE(asked.output.find("scan.pcd"), std::string::npos) << asked.output;
  const auto missing = semesh::test::runCommand(cli + dir.file("bare.ply") + " --color s_geom --screenshot " + dir.file("no.png"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("bare.ply"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("'s_geom'"), std::string::npos) << missing.output;
  EXPECT_FALSE(boost::filesystem::exists(dir.file("no.png")));
  const auto preset = semesh::test::runCommand(cli + dir.file("m.ply") + " --camera sideways --screenshot " + dir.file("x.png"));
  EXPECT_NE(preset.exit_code, 0);
  EXPECT_NE(preset.output.find("sideways"), std::string::npos) << preset.output;
}

TEST(LiveViewer, WatchesARunAndWritesItsLastView) {
  (void)display();
  const auto& rec = semesh::test::smallRecording();
  TempDir dir;
  const std::string base =
      "calibration: {camchain: " + rec.file("camchain.yaml") + ", lidar_imu: " + rec.file("lidar_imu.yaml") + "}\n"
      "source: {plugin: rosbag, path: " + rec.file("recording.bag") +
      ", topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}}\n"
      "odometry: {plugin: trajectory_file, path: " + rec.file("gt_trajectory.tum") + "}\n"
      "masks: {plugin: coco_panoptic, path: " + rec.file("masks") + "}\n"
      "transfer: {plugin: direct_projection}\n"
      "map: {voxel_size: 0.1}\n"
      "integrator: {plugin: semantic_tsdf}\n"
      "mesher: {plugin: marching_cubes, update_every: 2}\n"
      "exporters: [{plugin: ply}]\n";
  semesh::test::writeFile(dir.file("view.yaml"), base + "observers: [{plugin: vtk_viewer, hold: false, screenshot_at_end: last.png, max_fps: 20}]\n");
  const std::string cli = std::string("'") + SEMESH_CLI + "' run ";
  const auto run = semesh::test::runCommand(cli + dir.file("view.yaml") + " --out " + dir.file("out") + " --no-progress");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat last = cv::imread(dir.file("out/last.png"));
  ASSERT_FALSE(last.empty());
  EXPECT_EQ(last.cols, 1280);
  int drawn = 0;
  for (int y = 0; y < last.rows; y += 8)
    for (int x = 0; x < last.cols; x += 8) {
      const cv::Vec3b p = last.at<cv::Vec3b>(y, x);
      drawn += std::abs(p[0] - 36) + std::abs(p[1] - 31) + std::abs(p[2] - 31) > 30;  // not the background
    }
  EXPECT_GT(drawn, 500) << "the mesh should fill part of the picture";
  const std::string report = semesh::test::readFile(dir.file("out/report.json"));
  EXPECT_NE(report.find("\"viewer.frames_rendered\""), std::string::npos);
  EXPECT_TRUE(boost::filesystem::exists(dir.file("out/mesh.ply")));
  // --view on a machine without a display: a clear error before any data is read.
  semesh::test::writeFile(dir.file("plain.yaml"), base);
  const auto headless = semesh::test::runCommand("env -u DISPLAY " + cli + dir.file("plain.yaml") + " --view --out " + dir.file("o2"));
  EXPECT_NE(headless.exit_code, 0);
  EXPECT_NE(headless.output.find("X display"), std::string::npos) << headless.output;
  EXPECT_FALSE(boost::filesystem::exists(dir.file("o2/mesh.ply")));
}

TEST(EvalPictures, EvalMeshAndAblatePutPicturesBesideTheNumbers) {
  const auto& rec = semesh::test::smallRecording();
  TempDir dir;
  semesh::test::writeFile(dir.file("base.yaml"),
                          semesh::test::groundTruthPoseMeshPipeline(rec));
  semesh::test::writeFile(dir.file("grid.yaml"),
                          "base: base.yaml\n"
                          "recordings: [{name: small, set: [], gt: " + rec.file("gt_points.ply") + "}]\n"
                          "variants: [{name: geometry_only, set: [integrator.semantics=false]}]\n"
                          "eval: {samples: 20000, thresholds: [0.05, 0.1]}\n"
                          "pictures: true\n"
                          "pictures_camera: top\n");
  const std::string cli = std::string("env -u DISPLAY '") + SEMESH_CLI + "' ";
  const auto ablate = semesh::test::runCommand(cli + "ablate " + dir.file("grid.yaml") + " --out " + dir.file("out"));
  ASSERT_EQ(ablate.exit_code, 0) << ablate.output;
  const std::string md = semesh::test::readFile(dir.file("out/results.md"));
  EXPECT_NE(md.find("](small/geometry_only/eval_mesh.png)"), std::string::npos) << md;
  for (const char* f : {"eval_mesh.png", "eval_accuracy.png", "eval_completeness.png"}) {
    const cv::Mat img = cv::imread(dir.file(std::string("out/small/geometry_only/") + f));
    EXPECT_EQ(img.cols, 1280) << f;
  }
  const auto eval = semesh::test::runCommand(cli + "eval mesh --mesh " + dir.file("out/small/geometry_only/mesh.ply") + " --gt " +
                                             rec.file("gt_points.ply") + " --samples 20000 --pictures " + dir.file("pics/m") + " --md " +
                                             dir.file("pics/eval.md"));
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const std::string emd = semesh::test::readFile(dir.file("pics/eval.md"));
  EXPECT_NE(emd.find("](m_accuracy.png)"), std::string::npos) << emd;
  EXPECT_TRUE(boost::filesystem::exists(dir.file("pics/m_mesh.png")));
}

TEST(LiveViewer, KeysPauseStepAndRecolour) {
  (void)display();
  TempDir dir;
  live::ViewerSettings settings;
  settings.width = 320;
  settings.height = 240;
  settings.max_fps = 50;
  settings.render_share = 1.0;
  live::LiveViewer viewer(settings);
  auto mesh = std::make_shared<SemanticMesh>();
  const ViewData plane = twoClassPlane(0, 3);
  for (const auto& p : plane.points) {
    MeshVertex v{};
    v.x = p.x();
    v.y = p.y();
    v.z = p.z();
    v.label = p.x() < 0 ? 0 : 3;
    v.s_geom = (p.y() + 0.5f);
    mesh->vertices.push_back(v);
  }
  mesh->faces = plane.triangles;
  live::LiveUpdate u;
  u.blocks[BlockIndex(0, 0, 0)] = mesh;
  u.scan_number = 1;
  viewer.post(std::move(u));
  auto eventually = [](const std::function<bool()>& what) {
    for (int i = 0; i < 1000 && !what(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));  // up to 10 s on a loaded machine
    return what();
  };
  viewer.pressKey(' ');
  ASSERT_TRUE(eventually([&] { return viewer.paused(); }));
  std::atomic<bool> released{false};
  std::thread scan([&] {
    viewer.waitWhilePaused(nullptr);  // the pipeline after a scan
    released = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(released) << "a paused viewer holds the pipeline";
  viewer.pressKey('n');
  EXPECT_TRUE(eventually([&] { return released.load(); })) << "a step lets one scan through";
  scan.join();
  EXPECT_TRUE(viewer.paused());
  const std::atomic<bool> stop{true};
  viewer.waitWhilePaused(&stop);  // Ctrl-C while paused: returns at once
  viewer.pressKey(' ');
  ASSERT_TRUE(eventually([&] { return !viewer.paused(); }));
  viewer.waitWhilePaused(nullptr);
  viewer.pressKey('4');
  EXPECT_TRUE(eventually([&] { return viewer.colourMode() == "s_geom"; }));
  viewer.screenshot(dir.file("live.png"));
  const cv::Mat img = cv::imread(dir.file("live.png"));
  EXPECT_EQ(img.cols, 320);
  EXPECT_EQ(img.rows, 240);
  EXPECT_FALSE(viewer.closed());
}
