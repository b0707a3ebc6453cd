// The simulator's ground truth is right: LiDAR points lie on the ground-truth mesh, mask
// pixels carry the class of the triangle their ray hits (both checked by brute force,
// independently of Embree; closest points with eval's point-to-triangle code, itself
// checked against brute force in test_surface_distance), the IMU is the trajectory's derivative, and a fixed seed
// gives identical files.
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "semesh/util/ply.hpp"
#include "semesh/eval/surface_distance.hpp"
#include "sim_recording.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

/// Möller-Trumbore: distance along the ray, or < 0 for a miss.
double rayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-12) return -1;
  const double f = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = f * s.dot(h);
  if (u < 0 || u > 1) return -1;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = f * d.dot(q);
  if (v < 0 || u + v > 1) return -1;
  const double t = f * e2.dot(q);
  return t > 1e-6 ? t : -1;
}

Eigen::Vector3d vec(const MeshVertex& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

std::string bytesOf(const std::string& path) { return readFile(path); }

}  // namespace

TEST(Simulator, LidarPointsLieOnTheGroundTruthMesh) {
  const auto& rec = smallRecording();
  const SemanticMesh gt = readSemanticMeshPly(rec.file("gt_mesh.ply"));
  ASSERT_GT(gt.faces.size(), 1000u);
  const sim::SimWorld w(rec.options);
  const sim::RayCaster& caster = w.caster;
  const sim::LidarSim lidar(rec.options.lidar, sim::simLidarExtrinsic());
  const sim::SimulatedScan s = lidar.scan(caster, w.scene, w.trajectory, 0.5, rec.options.epoch, rec.options.seed, 5);
  int checked = 0;
  double worst = 0;
  for (std::size_t i = 0; i < s.points.size(); i += 97) {
    if (s.points[i].isZero()) continue;
    // The point was measured in frame L at its own firing time.
    const double t = toSeconds(s.stamp - rec.options.epoch) + s.t_ns[i] * 1e-9;
    const Eigen::Vector3d p = w.trajectory.at(t).T_W_I * sim::simLidarExtrinsic() * s.points[i].cast<double>();
    double best = 1e9;
    std::uint16_t best_label = 0;
    for (std::size_t f = 0; f < gt.faces.size(); ++f) {
      const auto& tri = gt.faces[f];
      const double d = (eval::closestPointOnTriangle(p, vec(gt.vertices[tri[0]]), vec(gt.vertices[tri[1]]), vec(gt.vertices[tri[2]])) - p).norm();
      if (d < best) {
        best = d;
        best_label = gt.face_label[f];
      }
    }
    worst = std::max(worst, best);
    EXPECT_LT(best, 5 * rec.options.lidar.range_noise + 1e-3) << "point " << i;
    if (best < 0.002) {
      EXPECT_EQ(best_label, s.truth[i].label);
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
  RecordProperty("worst_point_to_mesh_m", std::to_string(worst));
}

TEST(Simulator, MaskPixelsCarryTheClassOfTheTriangleTheirRayHits) {
  const auto& rec = smallRecording();
  const SemanticMesh gt = readSemanticMeshPly(rec.file("gt_mesh.ply"));
  const sim::SimWorld w(rec.options);
  const sim::RayCaster& caster = w.caster;
  sim::CameraOptions co = rec.options.camera;
  co.T_C_I = sim::simCameraExtrinsic(0);
  const double t = co.phase_s + 5 / co.rate_hz;
  const sim::RenderedFrame f = sim::CameraSim(co).render(caster, w.scene, ClassTable::ade20k(), w.trajectory, t, rec.options.epoch);
  const Eigen::Isometry3d T_W_C = w.trajectory.at(t).T_W_I * co.T_C_I.inverse();
  const cv::Matx33d K(co.fx, 0, co.cx, 0, co.fy, co.cy, 0, 0, 1);
  int checked = 0, agree = 0;
  for (int v = 3; v < co.height; v += 23)
    for (int u = 5; u < co.width; u += 29) {
      std::vector<cv::Point2f> px{cv::Point2f(static_cast<float>(u), static_cast<float>(v))}, n;
      cv::undistortPoints(px, n, K, co.radtan, cv::noArray(), cv::noArray(), cv::TermCriteria(3, 50, 1e-9));
      const Eigen::Vector3d d = (T_W_C.linear() * Eigen::Vector3d(n[0].x, n[0].y, 1.0)).normalized();
      double best = 1e9;
      int label = -1;
      for (std::size_t k = 0; k < gt.faces.size(); ++k) {
        const auto& tri = gt.faces[k];
        const double h = rayTriangle(T_W_C.translation(), d, vec(gt.vertices[tri[0]]), vec(gt.vertices[tri[1]]), vec(gt.vertices[tri[2]]));
        if (h > 0 && h < best) {
          best = h;
          label = gt.face_label[k];
        }
      }
      const int id = f.segments.at<std::int32_t>(v, u);
      if (label < 0) {
        EXPECT_EQ(id, 0);
        continue;
      }
      ASSERT_GT(id, 0) << "pixel " << u << "," << v;
      ++checked;
      for (const auto& s : f.segments_info)
        if (static_cast<int>(s.id) == id) agree += static_cast<int>(s.category_id) == label ? 1 : 0;
    }
  EXPECT_GT(checked, 80);
  // Pixels exactly on an edge between two triangles may go either way; nothing else may.
  EXPECT_GE(agree, checked - 2) << agree << " of " << checked;
}

TEST(Simulator, ImuIsTheTrajectorysDerivative) {
  const auto& rec = smallRecording();
  const sim::SimWorld w(rec.options);
  const double h = 1e-5;
  for (double t : {0.3, 0.9, 1.4}) {
    const auto s = w.trajectory.at(t), a = w.trajectory.at(t - h), b = w.trajectory.at(t + h);
    const Eigen::Vector3d v_fd = (b.T_W_I.translation() - a.T_W_I.translation()) / (2 * h);
    EXPECT_LT((v_fd - s.velocity).norm(), 1e-5) << t;
    const Eigen::Vector3d a_fd = (b.velocity - a.velocity) / (2 * h);
    EXPECT_LT((a_fd - s.acceleration).norm(), 1e-4) << t;
    const Eigen::Matrix3d dR = s.T_W_I.linear().transpose() * (b.T_W_I.linear() - a.T_W_I.linear()) / (2 * h);
    const Eigen::Vector3d w_fd(dR(2, 1), dR(0, 2), dR(1, 0));
    EXPECT_LT((w_fd - s.omega_body).norm(), 1e-5) << t;
  }
  sim::ImuOptions quiet = rec.options.imu;
  quiet.gyro_noise = quiet.accel_noise = quiet.gyro_bias_walk = quiet.accel_bias_walk = quiet.gyro_bias0 = quiet.accel_bias0 = 0;
  const auto imu = sim::simulateImu(w.trajectory, quiet, 0, 1);
  const auto s = w.trajectory.at(1.0);
  const ImuSample& m = imu[200];  // t = 1.0 s at 200 Hz
  EXPECT_LT((m.gyro - s.omega_body).norm(), 1e-12);
  const Eigen::Vector3d f = s.T_W_I.linear().transpose() * (s.acceleration + Eigen::Vector3d(0, 0, quiet.gravity));
  EXPECT_LT((m.accel - f).norm(), 1e-12);
}

TEST(Simulator, TrajectoryStaysInTheWalkwayAtWalkingSpeed) {
  const auto& rec = smallRecording();
  const sim::SimWorld w(rec.options);
  for (double t = 0; t <= rec.options.duration_s; t += 0.05) {
    const auto s = w.trajectory.at(t);
    const Eigen::Vector3d p = s.T_W_I.translation();
    EXPECT_GT(p.x(), w.scene.walk_min.x() - 0.5);
    EXPECT_LT(p.x(), w.scene.walk_max.x() + 0.5);
    EXPECT_GT(p.y(), w.scene.walk_min.y() - 0.5);
    EXPECT_LT(p.y(), w.scene.walk_max.y() + 0.5);
    const double speed = s.velocity.head<2>().norm();
    EXPECT_GT(speed, 0.4);
    EXPECT_LT(speed, 1.8);
  }
}

TEST(Simulator, ObservedPointsAreTheLidarsNoiseFreeHitsOnePerCell) {
  const auto& rec = smallRecording();
  const SemanticMesh gt = readSemanticMeshPly(rec.file("gt_mesh.ply"));
  const PlyData observed = readPly(rec.file("gt_observed.ply"));
  const PlyElement* v = observed.find("vertex");
  ASSERT_TRUE(v != nullptr);
  ASSERT_GT(v->count, 1000u);
  std::vector<Eigen::Vector3d> pts(v->count);
  std::vector<std::uint16_t> labels(v->count);
  std::set<std::array<long, 3>> cells;
  const double cell = rec.options.observed_cell;
  for (std::size_t i = 0; i < v->count; ++i) {
    pts[i] = Eigen::Vector3d(v->scalars.at("x")[i], v->scalars.at("y")[i], v->scalars.at("z")[i]);
    labels[i] = static_cast<std::uint16_t>(v->scalars.at("label")[i]);
    cells.insert({std::lround(std::floor(pts[i].x() / cell)), std::lround(std::floor(pts[i].y() / cell)), std::lround(std::floor(pts[i].z() / cell))});
  }
  EXPECT_EQ(cells.size(), v->count) << "one hit per cell";
  // Noise-free: on the ground-truth mesh (brute force over its triangles), with the class
  // of the triangle it lies on.
  int checked = 0, same_class = 0;
  for (std::size_t i = 0; i < pts.size(); i += 211) {
    double best = 1e9;
    std::uint16_t best_label = 0;
    for (std::size_t f = 0; f < gt.faces.size(); ++f) {
      const auto& tri = gt.faces[f];
      const double d = (eval::closestPointOnTriangle(pts[i], vec(gt.vertices[tri[0]]), vec(gt.vertices[tri[1]]), vec(gt.vertices[tri[2]])) - pts[i]).norm();
      if (d < best) {
        best = d;
        best_label = gt.face_label[f];
      }
    }
    EXPECT_LT(best, 1e-3) << "observed point " << i;
    same_class += best_label == labels[i];
    ++checked;
  }
  EXPECT_GT(checked, 5);
  EXPECT_GE(same_class, checked * 95 / 100);  // a hit on an edge between classes may sit on either side
  // Every return of a scan of the recording lies in a cell that kept a point.
  const sim::SimWorld w(rec.options);
  const sim::LidarSim lidar(rec.options.lidar, sim::simLidarExtrinsic());
  const sim::SimulatedScan s = lidar.scan(w.caster, w.scene, w.trajectory, 0.5, rec.options.epoch, rec.options.seed, 5);
  int returns = 0;
  for (std::size_t i = 0; i < s.truth.size(); i += 53) {
    if (s.truth[i].range <= 0) continue;
    const Eigen::Vector3d hit = s.truth[i].world.cast<double>();
    double nearest = 1e9;
    for (const Eigen::Vector3d& p : pts) nearest = std::min(nearest, (p - hit).norm());
    EXPECT_LE(nearest, cell * std::sqrt(3.0) + 1e-6) << "return " << i;
    ++returns;
  }
  EXPECT_GT(returns, 20);
}

TEST(Simulator, FixedSeedGivesIdenticalFiles) {
  TempDir d;
  sim::SimOptions a = smallSimOptions(d.file("a")), b = smallSimOptions(d.file("b"));
  a.duration_s = b.duration_s = 0.5;
  sim::runSimulation(a);
  sim::runSimulation(b);
  for (const char* f : {"recording.bag", "gt_mesh.ply", "gt_points.ply", "gt_observed.ply", "gt_trajectory.tum", "camchain.yaml"})
    EXPECT_TRUE(bytesOf(d.file(std::string("a/") + f)) == bytesOf(d.file(std::string("b/") + f))) << f;
  const std::string mask = "masks/cam0/" + std::to_string(a.epoch + fromSeconds(a.camera.phase_s)) + ".png";
  EXPECT_FALSE(bytesOf(d.file("a/" + mask)).empty()) << mask;
  EXPECT_TRUE(bytesOf(d.file("a/" + mask)) == bytesOf(d.file("b/" + mask)));
  sim::SimOptions c = smallSimOptions(d.file("c"));
  c.duration_s = 0.5;
  c.seed = a.seed + 1;
  sim::runSimulation(c);
  EXPECT_FALSE(bytesOf(d.file("a/recording.bag")) == bytesOf(d.file("c/recording.bag")));
}

TEST(Simulator, WrittenImagesAreTheFramesBesideTheirGroundTruthMasks) {
  // --write-images: one file per frame, named like its masks, with the frame's pixels
  // (training data for tools/segmodel).
  TempDir d;
  for (const char* format : {"jpeg", "raw"}) {
    sim::SimOptions o = smallSimOptions(d.file(format));
    o.duration_s = 0.5;
    o.image_format = format;
    o.write_images = true;
    const sim::SimSummary s = sim::runSimulation(o);
    const std::string ext = std::string(format) == "jpeg" ? ".jpg" : ".png";
    std::size_t images = 0;
    for (const auto& e : boost::filesystem::directory_iterator(d.file(std::string(format) + "/images/cam0"))) {
      ++images;
      EXPECT_EQ(e.path().extension().string(), ext);
      EXPECT_TRUE(boost::filesystem::exists(d.file(std::string(format) + "/masks_gt/cam0/" + e.path().stem().string() + ".png")))
          << e.path();
    }
    EXPECT_EQ(images, s.frames) << format;
    // The first frame: the render's pixels in the PNG, the bag's JPEG bytes (quality 92).
    const sim::SimWorld world(o);
    sim::CameraOptions co = o.camera;
    co.T_C_I = sim::simCameraExtrinsic(0);
    const sim::RenderedFrame truth =
        sim::CameraSim(co).render(world.caster, world.scene, ClassTable::ade20k(), world.trajectory, co.phase_s, o.epoch);
    const std::string file = d.file(std::string(format) + "/images/cam0/" + std::to_string(truth.stamp) + ext);
    if (ext == ".jpg") {
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", truth.image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 92});
      EXPECT_TRUE(bytesOf(file) == std::string(jpeg.begin(), jpeg.end()));
    } else {
      const cv::Mat written = cv::imread(file, cv::IMREAD_COLOR);
      ASSERT_EQ(written.size(), truth.image.size());
      EXPECT_EQ(cv::norm(written, truth.image, cv::NORM_INF), 0.0);
    }
  }
  // Without the option there is no images/ folder.
  sim::SimOptions plain = smallSimOptions(d.file("plain"));
  plain.duration_s = 0.2;
  sim::runSimulation(plain);
  EXPECT_FALSE(boost::filesystem::exists(d.file("plain/images")));
}

TEST(Simulator, ImperfectMasksDifferFromTheTruthButNotTooMuch) {
  const auto& rec = smallRecording();
  const std::string stem = std::to_string(rec.options.epoch + fromSeconds(rec.options.camera.phase_s + 0.5));
  const cv::Mat gt = cv::imread(rec.file("masks_gt/cam0/" + stem + ".png"));
  const cv::Mat noisy = cv::imread(rec.file("masks/cam0/" + stem + ".png"));
  ASSERT_FALSE(gt.empty());
  ASSERT_FALSE(noisy.empty());
  cv::Mat diff;
  cv::compare(gt.reshape(1), noisy.reshape(1), diff, cv::CMP_NE);
  const double changed = cv::countNonZero(diff) / static_cast<double>(diff.total());
  EXPECT_GT(changed, 0.002);
  EXPECT_LT(changed, 0.25);
}
