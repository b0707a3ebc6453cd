// Label transfer on real frames (../shared/data): KITTI (LiDAR + image + 3D boxes), a
// six-camera nuScenes frame, and PJLab scans with Segment-Anything instance masks. Masks
// are built from the given 2D boxes / masks; the points inside each object's 3D box must
// receive the object's label.
#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/io/pcd_io.h>

#include "semesh/camera_model.hpp"
#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

class StaticOdometry : public Odometry {
 public:
  void addImu(const ImuSample&) override {}
  bool processScan(const LidarScan&, OdometryOutput&) override { return false; }
  std::optional<Eigen::Isometry3d> poseAt(Timestamp) const override { return Eigen::Isometry3d::Identity(); }
};

CameraCalibration camera(const std::string& name, int w, int h, double fx, double fy, double cx, double cy, const Eigen::Isometry3d& T_C_L,
                         std::vector<double> radtan = {}) {
  CameraCalibration c;
  c.name = name;
  c.intrinsics.width = w;
  c.intrinsics.height = h;
  c.intrinsics.fx = fx;
  c.intrinsics.fy = fy;
  c.intrinsics.cx = cx;
  c.intrinsics.cy = cy;
  c.intrinsics.model = radtan.empty() ? DistortionModel::None : DistortionModel::RadTan;
  c.intrinsics.coeffs = std::move(radtan);
  c.T_C_I = T_C_L;  // I = L here
  return c;
}

/// Runs direct_projection once over `cloud` with one mask per camera.
LabelledCloud transfer(const LidarCloud::Ptr& cloud, const std::vector<CameraCalibration>& cams, const std::vector<std::shared_ptr<PanopticMask>>& masks) {
  Calibration calib;
  calib.cameras = cams;
  auto stage = makeStage<LabelTransfer>(StageKind::LabelTransfer, "direct_projection", "", calib);
  RunReport report;
  stage->start(report);
  OdometryOutput o;
  o.deskewed = cloud;
  std::vector<LabelledFrame> frames;
  for (std::size_t i = 0; i < masks.size(); ++i) {
    LabelledFrame f;
    f.frame.camera_index = static_cast<int>(i);
    f.mask = masks[i];
    frames.push_back(f);
  }
  StaticOdometry odo;
  LabelledCloud out;
  stage->transfer(TransferInput{o, frames, odo, calib, {}}, out);
  return out;
}

struct Box2d {
  cv::Rect2d rect;
  std::uint32_t category;
  double depth;
};

/// A panoptic mask of 2D boxes, far ones first so that nearer boxes cover them.
std::shared_ptr<PanopticMask> boxMask(int w, int h, std::vector<Box2d> boxes) {
  std::sort(boxes.begin(), boxes.end(), [](const Box2d& a, const Box2d& b) { return a.depth > b.depth; });
  auto m = std::make_shared<PanopticMask>();
  m->segment_ids = cv::Mat::zeros(h, w, CV_32S);
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const cv::Rect r = cv::Rect(boxes[i].rect) & cv::Rect(0, 0, w, h);
    m->segment_ids(r).setTo(static_cast<int>(i + 1));
    m->segments.push_back({static_cast<std::uint32_t>(i + 1), boxes[i].category, true, 1.0f});
  }
  return m;
}

std::vector<double> numbers(const std::string& line) {
  std::istringstream in(line.substr(line.find(':') + 1));
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  return v;
}

LidarCloud::Ptr readBin(const std::string& path, int floats_per_point) {
  std::ifstream in(path, std::ios::binary);
  std::vector<float> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<float> f(raw.size() / 4);
  in.clear();
  in.seekg(0);
  in.read(reinterpret_cast<char*>(f.data()), static_cast<std::streamsize>(f.size() * 4));
  auto cloud = std::make_shared<LidarCloud>();
  for (std::size_t i = 0; i + static_cast<std::size_t>(floats_per_point) <= f.size(); i += static_cast<std::size_t>(floats_per_point)) {
    LidarPoint p;
    p.x = f[i];
    p.y = f[i + 1];
    p.z = f[i + 2];
    p.intensity = f[i + 3];
    p.t_ns = 0;
    cloud->push_back(p);
  }
  return cloud;
}

/// Writes an image with the labelled points drawn in their class colour (test output).
void overlay(const std::string& image, const std::string& out, const LabelledCloud& pts, const CameraCalibration& cam) {
  cv::Mat img = cv::imread(image);
  const CameraModel model(cam.intrinsics);
  for (const auto& p : pts.points) {
    Eigen::Vector2d uv;
    if (!model.project(cam.T_C_I * p.getVector3fMap().cast<double>(), uv)) continue;
    const auto c = p.label == kNoLabel ? std::array<std::uint8_t, 3>{{160, 160, 160}} : distinctColour(p.label * 7u + 3u);
    cv::circle(img, cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())), p.label == kNoLabel ? 1 : 2, cv::Scalar(c[2], c[1], c[0]), -1);
  }
  boost::filesystem::create_directories(boost::filesystem::path(out).parent_path());
  cv::imwrite(out, img);
}

}  // namespace

TEST(RealFrames, KittiPointsInsideEachBoxGetItsClass) {
  const std::string dir = sharedData("kitti-object-3frames/training");
  std::map<std::string, std::vector<double>> calib;
  std::ifstream cf(dir + "/calib/000001.txt");
  for (std::string line; std::getline(cf, line);)
    if (line.find(':') != std::string::npos) calib[line.substr(0, line.find(':'))] = numbers(line);
  const auto& P2 = calib["P2"];
  Eigen::Matrix4d R0 = Eigen::Matrix4d::Identity(), Tr = Eigen::Matrix4d::Identity(), shift = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R0(r, c) = calib["R0_rect"][static_cast<std::size_t>(r * 3 + c)];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) Tr(r, c) = calib["Tr_velo_to_cam"][static_cast<std::size_t>(r * 4 + c)];
  shift(0, 3) = P2[3] / P2[0];  // camera 2 sits beside the rectified reference camera
  shift(1, 3) = P2[7] / P2[5];
  shift(2, 3) = P2[11];
  Eigen::Isometry3d T_C_L;
  T_C_L.matrix() = shift * R0 * Tr;
  const cv::Mat image = cv::imread(dir + "/image_2/000001.png");
  ASSERT_FALSE(image.empty());
  const CameraCalibration cam = camera("cam2", image.cols, image.rows, P2[0], P2[5], P2[2], P2[6], T_C_L);
  const std::map<std::string, std::uint32_t> ade{{"Car", 20}, {"Truck", 83}, {"Cyclist", 127}, {"Pedestrian", 12}, {"Van", 102}};
  struct Box3d {
    std::uint32_t category;
    double h, w, l, x, y, z, ry;
  };
  std::vector<Box2d> boxes2d;
  std::vector<Box3d> boxes3d;
  std::ifstream lf(dir + "/label_2/000001.txt");
  for (std::string line; std::getline(lf, line);) {
    std::istringstream in(line);
    std::string type;
    double trunc, occ, alpha, x1, y1, x2, y2, h, w, l, x, y, z, ry;
    in >> type >> trunc >> occ >> alpha >> x1 >> y1 >> x2 >> y2 >> h >> w >> l >> x >> y >> z >> ry;
    if (!ade.count(type)) continue;
    boxes2d.push_back({cv::Rect2d(x1, y1, x2 - x1, y2 - y1), ade.at(type), z});
    boxes3d.push_back({ade.at(type), h, w, l, x, y, z, ry});
  }
  ASSERT_EQ(boxes3d.size(), 3u);
  const auto cloud = readBin(dir + "/velodyne/000001.bin", 4);
  ASSERT_EQ(cloud->size(), 120268u);
  const LabelledCloud out = transfer(cloud, {cam}, {boxMask(image.cols, image.rows, boxes2d)});
  std::size_t inside_total = 0, right_total = 0;
  for (const auto& b : boxes3d) {
    std::size_t inside = 0, right = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out[i].views == 0) continue;
      // KITTI boxes: location is the bottom centre in rectified camera coordinates, y down.
      const Eigen::Vector3d p = (R0 * Tr * Eigen::Vector4d(out[i].x, out[i].y, out[i].z, 1)).head<3>() - Eigen::Vector3d(b.x, b.y, b.z);
      const double c = std::cos(b.ry), s = std::sin(b.ry);
      const double bx = c * p.x() - s * p.z(), bz = s * p.x() + c * p.z();
      if (std::abs(bx) > b.l / 2 || std::abs(bz) > b.w / 2 || p.y() > 0 || p.y() < -b.h) continue;
      ++inside;
      right += out[i].label == b.category ? 1 : 0;
    }
    EXPECT_GE(inside, 5u) << "box of class " << b.category;
    EXPECT_GE(right, 0.85 * inside) << "box of class " << b.category << ": " << right << " of " << inside;
    inside_total += inside;
    right_total += right;
  }
  EXPECT_GE(right_total, 0.9 * inside_total);
  overlay(dir + "/image_2/000001.png", std::string(SEMESH_BINARY_DIR) + "/test_output/kitti_label_transfer.png", out, cam);
}

TEST(RealFrames, NuScenesSixCamerasLabelTheBoxesTheySee) {
  const std::string dir = sharedData("mmdet3d-samples/demo/data/nuscenes");
  // The file holds NaN velocities, which JSON does not allow: read them as null.
  std::string text = readFile(dir + "/DERIVED_info_from_pkl.json");
  for (std::size_t at; (at = text.find("NaN")) != std::string::npos;) text.replace(at, 3, "null");
  const auto info = nlohmann::json::parse(text)["data_list"][0];
  std::vector<CameraCalibration> cams;
  std::vector<std::shared_ptr<PanopticMask>> masks;
  for (const auto& [name, img] : info["images"].items()) {
    const cv::Mat image = cv::imread(dir + "/" + img["img_path"].get<std::string>());
    ASSERT_FALSE(image.empty()) << name;
    const auto K = img["cam2img"];
    Eigen::Isometry3d T_C_L;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T_C_L.matrix()(r, c) = img["lidar2cam"][r][c].get<double>();
    cams.push_back(camera(name, image.cols, image.rows, K[0][0], K[1][1], K[0][2], K[1][2], T_C_L));
    std::vector<Box2d> boxes;
    for (const auto& ci : info["cam_instances"][name]) {
      const auto b = ci["bbox"];
      boxes.push_back({cv::Rect2d(b[0].get<double>(), b[1].get<double>(), b[2].get<double>() - b[0].get<double>(), b[3].get<double>() - b[1].get<double>()),
                       ci["bbox_label"].get<std::uint32_t>() + 100, ci["depth"].get<double>()});
    }
    masks.push_back(boxMask(image.cols, image.rows, boxes));
  }
  ASSERT_EQ(cams.size(), 6u);
  const auto cloud = readBin(dir + "/" + info["lidar_points"]["lidar_path"].get<std::string>(), 5);
  ASSERT_EQ(cloud->size(), 34688u);
  const LabelledCloud out = transfer(cloud, cams, masks);
  std::size_t inside_total = 0, right_total = 0, boxes_checked = 0, multi_view = 0;
  for (const auto& inst : info["instances"]) {
    const auto b = inst["bbox_3d"];
    const double x = b[0], y = b[1], z = b[2], dx = b[3], dy = b[4], dz = b[5], yaw = b[6];
    const std::uint32_t category = inst["bbox_label_3d"].get<std::uint32_t>() + 100;
    std::size_t inside = 0, right = 0;
    for (const auto& p : out.points) {
      if (p.views == 0) continue;
      // mmdet3d LiDAR boxes: bottom centre, dx along the heading.
      const double px = p.x - x, py = p.y - y, c = std::cos(-yaw), s = std::sin(-yaw);
      const double bx = c * px - s * py, by = s * px + c * py, bz = p.z - z;
      if (std::abs(bx) > dx / 2 || std::abs(by) > dy / 2 || bz < 0 || bz > dz) continue;
      ++inside;
      right += p.label == category ? 1 : 0;
    }
    if (inside < 10) continue;
    ++boxes_checked;
    inside_total += inside;
    right_total += right;
  }
  for (const auto& p : out.points) multi_view += p.views >= 2 ? 1 : 0;
  EXPECT_GE(boxes_checked, 5u);
  EXPECT_GE(right_total, 0.85 * inside_total) << right_total << " of " << inside_total;
  EXPECT_GT(multi_view, 50u);  // neighbouring cameras overlap
}

TEST(RealFrames, SegmentAnythingMasksAgreeWithTheLidarGeometry) {
  // Class-agnostic instance masks: a point takes the instance of the mask it falls in. With
  // the published extrinsic, the points of one object's mask lie at one depth; with the
  // extrinsic turned by 3 degrees (the calibration tool's own initial error) they spill onto
  // what is behind.
  const std::string dir = sharedData("sensorscalib-pjlab/lidar2camera/auto_calib_v2.0/data/ours/1");
  std::map<std::string, std::vector<double>> calib;
  std::ifstream cf(dir + "/calib.txt");
  for (std::string line; std::getline(cf, line);)
    if (line.find(':') != std::string::npos) calib[line.substr(0, line.find(':'))] = numbers(line);
  Eigen::Isometry3d T_C_L = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T_C_L.matrix()(r, c) = calib["T"][static_cast<std::size_t>(r * 4 + c)];
  const auto& K = calib["K"];
  pcl::PCLPointCloud2 raw;
  pcl::PointCloud<pcl::PointXYZI> xyz;
  ASSERT_EQ(pcl::io::loadPCDFile(dir + "/calib.pcd", xyz), 0);
  auto cloud = std::make_shared<LidarCloud>();
  for (const auto& q : xyz.points) {
    if (!std::isfinite(q.x)) continue;
    LidarPoint p;
    p.x = q.x;
    p.y = q.y;
    p.z = q.z;
    p.t_ns = 0;
    cloud->push_back(p);
  }
  auto mask = std::make_shared<PanopticMask>();
  int w = 0, h = 0;
  for (int i = 0;; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "/%03d.png", i);
    const cv::Mat m = cv::imread(dir + "/masks" + name, cv::IMREAD_GRAYSCALE);
    if (m.empty()) break;
    if (mask->segment_ids.empty()) {
      w = m.cols;
      h = m.rows;
      mask->segment_ids = cv::Mat::zeros(h, w, CV_32S);
    }
    // Objects only (under 2 % of the image): road, sky and vegetation masks span every depth.
    if (cv::countNonZero(m > 127) > 0.02 * m.total()) continue;
    mask->segment_ids.setTo(i + 1, m > 127);
    mask->segments.push_back({static_cast<std::uint32_t>(i + 1), 0, true, 1.0f});
  }
  ASSERT_GT(mask->segments.size(), 20u);
  auto coherence = [&](const Eigen::Isometry3d& T) {
    const CameraCalibration cam = camera("cam0", w, h, K[0], K[4], K[2], K[5], T, calib["D"]);
    const LabelledCloud out = transfer(cloud, {cam}, {mask});
    std::map<std::uint32_t, std::vector<double>> depth;
    for (const auto& p : out.points)
      if (p.label != kNoLabel) depth[p.instance].push_back((T * p.getVector3fMap().cast<double>()).z());
    std::size_t near = 0, total = 0;
    for (auto& [id, d] : depth) {
      if (d.size() < 30) continue;
      std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
      const double med = d[d.size() / 2];
      for (double x : d) near += std::abs(x - med) < 0.15 * med ? 1 : 0;
      total += d.size();
    }
    return total ? static_cast<double>(near) / total : 0.0;
  };
  Eigen::Isometry3d turned = T_C_L;
  turned.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * T_C_L.linear();  // the tool's own initial error
  const double right = coherence(T_C_L), wrong = coherence(turned);
  RecordProperty("coherence_published", std::to_string(right));
  RecordProperty("coherence_turned", std::to_string(wrong));
  std::printf("depth coherence of mask points: published extrinsic %.3f, turned by 3 deg %.3f\n", right, wrong);
  EXPECT_GT(right, 0.6) << right;
  EXPECT_GT(right, wrong + 0.03) << right << " vs " << wrong;
}
