// semesh's projection against OpenCV's, for every camera model.
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "semesh/camera_model.hpp"

using namespace semesh;

namespace {

CameraIntrinsics intrinsics(DistortionModel m, std::vector<double> k) {
  CameraIntrinsics in;
  in.width = 752;
  in.height = 480;
  in.fx = 425.0;
  in.fy = 426.8;
  in.cx = 386.0;
  in.cy = 241.9;
  in.model = m;
  in.coeffs = std::move(k);
  return in;
}

void compareWithOpenCv(const CameraIntrinsics& in) {
  const CameraModel model(in);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.8, 0.8), z(0.5, 30);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 2000; ++i) {
    const double d = z(rng);
    pts.emplace_back(xy(rng) * d, xy(rng) * d * 0.6, d);
  }
  std::vector<cv::Point2d> ref;
  const cv::Matx33d K(in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  if (in.model == DistortionModel::Equidistant) {
    cv::fisheye::projectPoints(pts, ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, in.coeffs);
  } else {
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, in.coeffs, ref);
  }
  int inside = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p(pts[i].x, pts[i].y, pts[i].z);
    const Eigen::Vector2d uv = model.distort(p);
    EXPECT_NEAR(uv.x(), ref[i].x, 1e-6) << i;
    EXPECT_NEAR(uv.y(), ref[i].y, 1e-6) << i;
    Eigen::Vector2d px;
    if (model.project(p, px)) {
      ++inside;
      EXPECT_GE(px.x(), -0.5);
      EXPECT_LT(px.x(), in.width - 0.5);
    }
  }
  EXPECT_GT(inside, 500);
}

}  // namespace

TEST(CameraModel, RadTanFourCoefficientsMatchesOpenCv) {
  compareWithOpenCv(intrinsics(DistortionModel::RadTan, {-0.288, 0.0746, 7.8e-4, -2.3e-4}));  // NTU VIRAL left
}

TEST(CameraModel, RadTanFiveCoefficientsMatchesOpenCv) {
  compareWithOpenCv(intrinsics(DistortionModel::RadTan, {-0.12, 0.03, 5e-4, -3e-4, 0.004}));
}

TEST(CameraModel, EquidistantMatchesOpenCvFisheye) {
  compareWithOpenCv(intrinsics(DistortionModel::Equidistant, {-0.0411, -0.0024, 0.0034, -0.0019}));  // Oxford Spires front
}

TEST(CameraModel, PinholeWithoutDistortionMatchesOpenCv) { compareWithOpenCv(intrinsics(DistortionModel::None, {})); }

TEST(CameraModel, RejectsPointsBehindOrWhereRadTanFoldsBack) {
  // Strong barrel distortion: x_d = r - 0.5 r^3 turns back beyond r = 0.82.
  const CameraModel model(intrinsics(DistortionModel::RadTan, {-0.5, 0.0, 0.0, 0.0}));
  Eigen::Vector2d uv;
  EXPECT_FALSE(model.project(Eigen::Vector3d(0, 0, -5), uv));
  EXPECT_FALSE(model.project(Eigen::Vector3d(0, 0, 0.01), uv));
  // Far outside the field of view, the model folds this point back into the image; it
  // must not be projected.
  const Eigen::Vector3d wide(1.2, 0.0, 1.0);
  const Eigen::Vector2d folded = model.distort(wide);
  EXPECT_GT(folded.x(), 0.0);
  EXPECT_LT(folded.x(), 752.0);
  EXPECT_FALSE(model.project(wide, uv));
  EXPECT_TRUE(model.project(Eigen::Vector3d(0.1, 0.1, 2.0), uv));
}
