// Label transfer on constructed frames where the right label of every point is known:
// exact masks and poses give 100 % precision; ignoring the motion between the LiDAR and
// camera stamps does not; each filter does what it says on a constructed boundary; several
// cameras agree.
#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

constexpr int kW = 64, kH = 48;
constexpr double kF = 50.0, kCx = 32.0, kCy = 24.0, kWallZ = 5.0, kSpeed = 1.0;

/// The platform moves along x at kSpeed; every frame (I = L = C) shares the pose.
class SlidingOdometry : public Odometry {
 public:
  void addImu(const ImuSample&) override {}
  bool processScan(const LidarScan&, OdometryOutput&) override { return false; }
  std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const override { return at(t); }
  static Eigen::Isometry3d at(Timestamp t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = kSpeed * toSeconds(t);
    return T;
  }
};

Calibration cameras(int n) {
  Calibration c;
  for (int i = 0; i < n; ++i) {
    CameraCalibration cam;
    cam.name = "cam" + std::to_string(i);
    cam.intrinsics.width = kW;
    cam.intrinsics.height = kH;
    cam.intrinsics.fx = cam.intrinsics.fy = kF;
    cam.intrinsics.cx = kCx;
    cam.intrinsics.cy = kCy;
    c.cameras.push_back(cam);
  }
  c.has_lidar_imu = true;
  return c;
}

/// A wall at z = 5 whose left part (x < x_split, world) is `left` and right part `right`,
/// as the camera sees it at t_C: segment 1 left of the image centre, 2 right of it.
std::shared_ptr<PanopticMask> halfMask(std::uint32_t left, std::uint32_t right, float score_left = 0.9f, float score_right = 0.9f) {
  auto m = std::make_shared<PanopticMask>();
  m->segment_ids = cv::Mat(kH, kW, CV_32S, cv::Scalar(1));
  m->segment_ids(cv::Rect(kW / 2, 0, kW / 2, kH)).setTo(2);
  m->segments = {{1, left, false, score_left}, {2, right, true, score_right}};
  return m;
}

/// One point on the wall through every pixel centre seen from the camera at t_C, in the
/// LiDAR frame at t_L. `truth[i]` is 0 for points left of the class border, 1 right of it.
LidarCloud::Ptr wallPoints(Timestamp t_L, Timestamp t_C, std::vector<int>& truth) {
  auto cloud = std::make_shared<LidarCloud>();
  const Eigen::Isometry3d T_L_W = SlidingOdometry::at(t_L).inverse(), T_W_C = SlidingOdometry::at(t_C);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector3d p_C((u - kCx) / kF * kWallZ, (v - kCy) / kF * kWallZ, kWallZ);
      const Eigen::Vector3d p_L = T_L_W * T_W_C * p_C;
      LidarPoint q;
      q.x = static_cast<float>(p_L.x());
      q.y = static_cast<float>(p_L.y());
      q.z = static_cast<float>(p_L.z());
      q.t_ns = 0;
      cloud->push_back(q);
      truth.push_back(u >= kW / 2 ? 1 : 0);
    }
  return cloud;
}

struct Transfer {
  Calibration calib;
  std::unique_ptr<LabelTransfer> stage;
  std::vector<std::unique_ptr<ProjectionFilter>> filters;
  RunReport report;
  SlidingOdometry odo;

  Transfer(int n_cams, const std::string& params) : calib(cameras(n_cams)) {
    stage = makeStage<LabelTransfer>(StageKind::LabelTransfer, "direct_projection", params, calib);
    stage->start(report);
  }
  void addFilter(const std::string& plugin, const std::string& params) {
    filters.push_back(makeStage<ProjectionFilter>(StageKind::ProjectionFilter, plugin, params, calib));
    filters.back()->start(report);
  }
  LabelledCloud run(const LidarCloud::Ptr& pts, Timestamp t_L, const std::vector<LabelledFrame>& frames) {
    OdometryOutput o;
    o.stamp = t_L;
    o.T_W_I = SlidingOdometry::at(t_L);
    o.deskewed = pts;
    std::vector<ProjectionFilter*> fp;
    for (auto& f : filters) fp.push_back(f.get());
    std::vector<LabelledFrame> prepared = frames;
    for (auto& f : prepared) {
      auto m = std::make_shared<PanopticMask>(*f.mask);
      m->segment_ids = f.mask->segment_ids.clone();
      for (auto& filt : filters) filt->prepareMask(*m);
      f.mask = m;
    }
    LabelledCloud out;
    stage->transfer(TransferInput{o, prepared, odo, calib, fp}, out);
    return out;
  }
};

LabelledFrame frame(Timestamp t, int camera, std::shared_ptr<PanopticMask> m) {
  LabelledFrame f;
  f.frame.stamp = t;
  f.frame.camera_index = camera;
  f.mask = std::move(m);
  return f;
}

double precision(const LabelledCloud& out, const std::vector<int>& truth, std::uint16_t left, std::uint16_t right, double* coverage = nullptr) {
  std::size_t labelled = 0, right_ones = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].label == kNoLabel) continue;
    ++labelled;
    right_ones += out[i].label == (truth[i] ? right : left) ? 1 : 0;
  }
  if (coverage) *coverage = static_cast<double>(labelled) / out.size();
  return labelled ? static_cast<double>(right_ones) / labelled : 0.0;
}

/// The wall's points, then those of a post 2 m from the camera covering the image columns
/// 20..23 (kH rows x 4 columns, `post_first` their first index).
LidarCloud::Ptr wallWithPost(std::size_t& post_first) {
  std::vector<int> truth;
  auto pts = wallPoints(0, 0, truth);
  post_first = pts->size();
  for (int v = 0; v < kH; ++v)
    for (int u = 20; u < 24; ++u) {
      LidarPoint q;
      const double z = 2.0;
      q.x = static_cast<float>((u - kCx) / kF * z);
      q.y = static_cast<float>((v - kCy) / kF * z);
      q.z = static_cast<float>(z);
      pts->push_back(q);
    }
  return pts;
}
std::size_t wallAt(int v, int u) { return static_cast<std::size_t>(v * kW + u); }
std::size_t postAt(std::size_t post_first, int v, int u) { return post_first + static_cast<std::size_t>(v * 4 + (u - 20)); }

}  // namespace

TEST(DirectProjection, ExactMasksAndPosesGiveEveryPointItsLabel) {
  // The camera fires 30 ms after the scan end while the platform moves at 1 m/s.
  const Timestamp t_L = 10 * kNsPerSecond, t_C = t_L + 30000000;
  std::vector<int> truth;
  const auto pts = wallPoints(t_L, t_C, truth);
  Transfer tr(1, "");
  const LabelledCloud out = tr.run(pts, t_L, {frame(t_C, 0, halfMask(0, 42))});
  double coverage = 0;
  EXPECT_DOUBLE_EQ(precision(out, truth, 0, 42, &coverage), 1.0);
  EXPECT_DOUBLE_EQ(coverage, 1.0);
  EXPECT_EQ(out[0].views, 1);
  EXPECT_FLOAT_EQ(out[0].confidence, 0.9f);
  EXPECT_EQ(out[0].index, 0u);
  EXPECT_NE(out[0].instance, out[kW - 1].instance);  // two segments, two instances
}

TEST(DirectProjection, WithoutMotionCorrectionTheBorderIsWrong) {
  // 100 ms between the stamps at 1 m/s: the camera moved 10 cm, 1 px at 5 m.
  const Timestamp t_L = 10 * kNsPerSecond, t_C = t_L + 100000000;
  std::vector<int> truth;
  const auto pts = wallPoints(t_L, t_C, truth);
  Transfer corrected(1, ""), static_only(1, "{motion_correction: false}");
  EXPECT_DOUBLE_EQ(precision(corrected.run(pts, t_L, {frame(t_C, 0, halfMask(0, 42))}), truth, 0, 42), 1.0);
  const double p = precision(static_only.run(pts, t_L, {frame(t_C, 0, halfMask(0, 42))}), truth, 0, 42);
  EXPECT_LT(p, 0.99);
  EXPECT_GT(p, 0.9);
}

TEST(DirectProjection, LowScoresAndVoidGiveNoLabel) {
  std::vector<int> truth;
  const auto pts = wallPoints(0, 0, truth);
  Transfer tr(1, "{min_score: 0.5}");
  auto m = halfMask(0, 42, 0.9f, 0.3f);
  m->segment_ids.row(0).setTo(0);  // void
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, m)});
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i < static_cast<std::size_t>(kW) || truth[i]) {
      EXPECT_EQ(out[i].label, kNoLabel) << i;
    } else {
      EXPECT_EQ(out[i].label, 0) << i;
    }
  }
}

TEST(DirectProjection, SeveralCamerasTakeTheBestAgreeingLabel) {
  std::vector<int> truth;
  const auto pts = wallPoints(0, 0, truth);
  {
    Transfer tr(3, "");
    // cam0: wall 0.9; cam1 and cam2: column 0.6 and 0.5 -> column has more support (1.1).
    const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, halfMask(0, 0, 0.9f, 0.9f)), frame(0, 1, halfMask(42, 42, 0.6f, 0.6f)),
                                              frame(0, 2, halfMask(42, 42, 0.5f, 0.5f))});
    EXPECT_EQ(out[0].label, 42);
    EXPECT_FLOAT_EQ(out[0].confidence, 0.6f);
    EXPECT_EQ(out[0].views, 3);
  }
  {
    Transfer tr(2, "");
    const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, halfMask(0, 0, 0.9f, 0.9f)), frame(0, 1, halfMask(42, 42, 0.6f, 0.6f))});
    EXPECT_EQ(out[0].label, 0);
  }
}

TEST(DirectProjection, BadFramesAreNamedOrWarned) {
  std::vector<int> truth;
  auto pts = wallPoints(0, 0, truth);
  Transfer tr(1, "");
  auto wrong = std::make_shared<PanopticMask>();
  wrong->segment_ids = cv::Mat(10, 10, CV_32S, cv::Scalar(1));
  EXPECT_THROW(tr.run(pts, 0, {frame(0, 0, wrong)}), DataError);
  for (auto& p : pts->points) p.z = -p.z;  // everything behind the camera
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, halfMask(0, 42))});
  for (const auto& p : out.points) EXPECT_EQ(p.label, kNoLabel);
  EXPECT_NE(tr.report.toJson()["warnings"].dump().find("no LiDAR point lies in front of cam0"), std::string::npos);
}

TEST(ProjectionFilters, MaskErosionClearsTheBorderPixels) {
  Transfer tr(1, "");
  tr.addFilter("mask_erosion", "{kernel: 3}");
  auto m = halfMask(0, 42);
  tr.filters[0]->prepareMask(*m);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, kW / 2 - 1), 0);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, kW / 2), 0);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, kW / 2 - 2), 1);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, kW / 2 + 1), 2);
  EXPECT_EQ(m->segment_ids.at<std::int32_t>(0, 0), 1);  // the image edge is no border
}

TEST(ProjectionFilters, BoundaryDistanceRejectsPointsNearABorder) {
  std::vector<int> truth;
  const auto pts = wallPoints(0, 0, truth);
  Transfer tr(1, "");
  tr.addFilter("boundary_distance", "{min_distance: 4}");
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, halfMask(0, 42))});
  for (int u : {kW / 2 - 4, kW / 2 - 1, kW / 2, kW / 2 + 3}) EXPECT_EQ(out[static_cast<std::size_t>(20 * kW + u)].label, kNoLabel) << u;
  for (int u : {kW / 2 - 5, kW / 2 + 4, 3}) EXPECT_NE(out[static_cast<std::size_t>(20 * kW + u)].label, kNoLabel) << u;
  EXPECT_EQ(tr.report.counter("transfer.rejected_boundary_distance"), 8 * kH);
  // The filter keeps each mask's border band: another mask (the border at column 40) gets
  // its own, and the first one's is still right when it comes again.
  auto moved = halfMask(0, 42);
  moved->segment_ids(cv::Rect(kW / 2, 0, 8, kH)).setTo(1);
  const auto first = halfMask(0, 42);
  for (const auto& m : {first, moved, first, moved}) {
    ProjectedPoints p;
    for (int u : {kW / 2, kW / 2 + 8}) {
      p.pixels.emplace_back(static_cast<float>(u), 20.0f);
      p.depths.push_back(5.0f);
      p.indices.push_back(static_cast<std::uint32_t>(p.indices.size()));
    }
    p.keep.assign(2, 1);
    tr.filters[0]->filter(*m, p);
    const bool border_at_40 = m == moved;
    EXPECT_EQ(p.keep[0], border_at_40 ? 1 : 0);  // column 32
    EXPECT_EQ(p.keep[1], border_at_40 ? 0 : 1);  // column 40
  }
}

TEST(ProjectionFilters, DepthDiscontinuityRejectsPointsBehindAForegroundEdge) {
  // A post 2 m away in front of the wall, covering the image columns 20..23: the mask says
  // "post" there. Wall points just beside the post at 5 m are kept, wall points behind it
  // (which the camera cannot see) are rejected.
  std::size_t post_first = 0;
  const auto pts = wallWithPost(post_first);
  auto m = halfMask(0, 42);
  m->segment_ids(cv::Rect(20, 0, 4, kH)).setTo(3);
  m->segments.push_back({3, 38, true, 0.9f});
  Transfer tr(1, "");
  tr.addFilter("depth_discontinuity", "");
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, m)});
  EXPECT_EQ(out[wallAt(20, 21)].label, kNoLabel);  // behind the post
  EXPECT_EQ(out[postAt(post_first, 20, 21)].label, 38);
  EXPECT_EQ(out[wallAt(20, 5)].label, 0);  // open wall, far from the post
  EXPECT_GT(tr.report.counter("transfer.rejected_depth_discontinuity"), 0);
}

// Thin structures (railing class 38, thin: true in the built-in table). The scene: the wall
// at 5 m and a post 2 m from the camera covering the image columns 20..23.
namespace {

constexpr std::uint32_t kRailing = 38;

/// Wall (segment 1, class 0) everywhere, a railing segment 3 over columns [u0, u1).
std::shared_ptr<PanopticMask> railingMask(int u0, int u1, float score = 0.9f) {
  auto m = std::make_shared<PanopticMask>();
  m->segment_ids = cv::Mat(kH, kW, CV_32S, cv::Scalar(1));
  m->segment_ids(cv::Rect(u0, 0, u1 - u0, kH)).setTo(3);
  m->segments = {{1, 0, false, 0.9f}, {3, kRailing, true, score}};
  return m;
}

}  // namespace

TEST(ThinStructures, TheBorderFiltersLeaveThinSegmentsWhole) {
  for (bool keep : {true, false}) {
    Transfer tr(1, "");
    tr.addFilter("mask_erosion", std::string("{kernel: 3, keep_thin: ") + (keep ? "true" : "false") + "}");
    auto m = railingMask(20, 22);  // two pixels wide: no 3 x 3 window inside it
    tr.filters[0]->prepareMask(*m);
    EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, 20), keep ? 3 : 0) << keep;
    EXPECT_EQ(m->segment_ids.at<std::int32_t>(10, 19), 0);  // the wall beside it is still eroded
  }
  std::size_t post = 0;
  const auto pts = wallWithPost(post);
  for (bool keep : {true, false}) {
    Transfer tr(1, "");
    tr.addFilter("boundary_distance", std::string("{min_distance: 4, keep_thin: ") + (keep ? "true" : "false") + "}");
    const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, railingMask(20, 24))});
    EXPECT_EQ(out[postAt(post, 20, 21)].label, keep ? kRailing : kNoLabel) << keep;
    EXPECT_EQ(out[wallAt(20, 18)].label, kNoLabel);  // the wall's own border points still go
  }
}

TEST(ThinStructures, TheBleedCheckRejectsAWallLabelOnAPost) {
  // The wall's mask covers the post whole (its boundary error is wider than the post).
  std::size_t post = 0;
  const auto pts = wallWithPost(post);
  auto wall_only = std::make_shared<PanopticMask>();
  wall_only->segment_ids = cv::Mat(kH, kW, CV_32S, cv::Scalar(1));
  wall_only->segments = {{1, 0, false, 0.9f}};
  for (bool check : {true, false}) {
    Transfer tr(1, "");
    tr.addFilter("depth_discontinuity", std::string("{bleed_check: ") + (check ? "true" : "false") + "}");
    const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, wall_only)});
    EXPECT_EQ(out[postAt(post, 20, 21)].label, check ? kNoLabel : 0) << check;
    EXPECT_EQ(out[wallAt(20, 10)].label, 0);  // the wall itself keeps its label
    EXPECT_EQ(tr.report.counter("transfer.rejected_bleeding") > 0, check);
  }
  // A thin segment's own far points (its bleeding) do not make its near points suspect.
  Transfer tr(1, "");
  tr.addFilter("depth_discontinuity", "");
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, railingMask(18, 26))});
  EXPECT_EQ(out[postAt(post, 20, 21)].label, kRailing);
}

TEST(ThinStructures, ThinSegmentsKeepThePostAndRejectWhatTheMaskBledOnto) {
  // The railing's mask bled two pixels onto the wall on each side (columns 18..25). At this
  // camera's 50 px focal length the post is 16 cm across: the width bound is raised.
  std::size_t post = 0;
  const auto pts = wallWithPost(post);
  Transfer tr(1, "");
  tr.addFilter("thin_segments", "{max_half_width: 0.5}");
  const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, railingMask(18, 26))});
  for (int u = 20; u < 24; ++u) EXPECT_EQ(out[postAt(post, 20, u)].label, kRailing) << u;
  for (int u : {18, 19, 24, 25}) EXPECT_EQ(out[wallAt(20, u)].label, kNoLabel) << u;  // 3 m behind the post
  EXPECT_EQ(out[wallAt(20, 10)].label, 0);
  EXPECT_GT(tr.report.counter("transfer.rejected_thin_behind"), 0);
}

TEST(ThinStructures, ThinSegmentsRejectRailingLabelsOnAFlatWall) {
  std::vector<int> truth;
  const auto wall = wallPoints(0, 0, truth);
  {
    // Two pixels (10 cm each at 5 m) of "railing" on the bare wall: nothing lies behind them.
    Transfer tr(1, "");
    tr.addFilter("thin_segments", "");
    const LabelledCloud out = tr.run(wall, 0, {frame(0, 0, railingMask(40, 42))});
    EXPECT_EQ(out[wallAt(20, 41)].label, kNoLabel);
    EXPECT_EQ(tr.report.counter("transfer.rejected_thin_not_in_front"), 2 * kH);
  }
  {
    // Twenty pixels at 5 m are a metre across: a wall segment given the railing class.
    Transfer tr(1, "");
    tr.addFilter("thin_segments", "");
    const LabelledCloud out = tr.run(wall, 0, {frame(0, 0, railingMask(30, 50))});
    EXPECT_EQ(out[wallAt(20, 31)].label, kNoLabel);
    EXPECT_EQ(out[wallAt(20, 40)].label, kNoLabel);
    EXPECT_EQ(tr.report.counter("transfer.rejected_thin_blob"), 20 * kH);
  }
  {
    // A doubtful thin segment gives nothing, even on the post.
    std::size_t post = 0;
    const auto pts = wallWithPost(post);
    Transfer tr(1, "");
    tr.addFilter("thin_segments", "{min_score: 0.5, max_half_width: 0.5}");
    const LabelledCloud out = tr.run(pts, 0, {frame(0, 0, railingMask(20, 24, 0.4f))});
    EXPECT_EQ(out[postAt(post, 20, 21)].label, kNoLabel);
    EXPECT_GT(tr.report.counter("transfer.rejected_thin_unsure"), 0);
  }
}

TEST(DirectProjection, LabelledScansAreWrittenByTheEndAndAFailedWriteIsNamed) {
  // The labelled scans are written on a thread of their own; finish() waits for them.
  TempDir dir;
  const std::string out_dir = dir.file("out");
  boost::filesystem::create_directories(out_dir);
  const Calibration calib = cameras(1);
  std::vector<int> truth;
  auto written = makeStage<LabelTransfer>(StageKind::LabelTransfer, "direct_projection", "{write_labelled: true}", calib,
                                          ClassTable::ade20k(), out_dir);
  RunReport report;
  written->start(report);
  SlidingOdometry odo;
  auto runAt = [&](LabelTransfer& stage, Timestamp t_L) {
    OdometryOutput o;
    o.stamp = t_L;
    o.T_W_I = SlidingOdometry::at(t_L);
    o.deskewed = wallPoints(t_L, t_L + 30000000, truth);
    std::vector<LabelledFrame> frames{frame(t_L + 30000000, 0, halfMask(0, 42))};
    LabelledCloud out;
    stage.transfer(TransferInput{o, frames, odo, calib, {}}, out);
    return out.size();
  };
  std::size_t points = 0;
  for (int k = 0; k < 6; ++k) points = runAt(*written, (10 + k) * kNsPerSecond);
  written->finish();
  std::size_t files = 0;
  for (boost::filesystem::directory_iterator it(out_dir + "/labelled"), end; it != end; ++it) {
    ++files;
    EXPECT_EQ(it->path().extension(), ".pcd") << it->path();  // no temporary file left behind
    EXPECT_GT(boost::filesystem::file_size(it->path()), points * 20) << it->path();
  }
  EXPECT_EQ(files, 6u);

  // A folder that cannot take the files (a file where the folder was): the run learns of
  // it, with the file named, at the next scan or at the end.
  auto failing = makeStage<LabelTransfer>(StageKind::LabelTransfer, "direct_projection", "{write_labelled: true}", calib,
                                          ClassTable::ade20k(), dir.file("out2"));
  failing->start(report);
  boost::filesystem::remove_all(dir.file("out2/labelled"));
  writeFile(dir.file("out2/labelled"), "not a folder\n");
  try {
    for (int k = 0; k < 6; ++k) runAt(*failing, (10 + k) * kNsPerSecond);
    failing->finish();
    FAIL() << "a labelled scan that could not be written went unnoticed";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(dir.file("out2/labelled/")), std::string::npos) << e.what();
  }
}
