// Cameras: rendered images and panoptic masks.
#include <cmath>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "rng.hpp"
#include "semesh/sim/sensors.hpp"

namespace semesh::sim {

namespace {

/// The simulated world's paint by class: fixed, apart from the display palette of the
/// class table, which may change without repainting the world (the shipped segmentation
/// model learnt these colours, and recordings made before stay the same). A class's paint
/// is its distinctColour with five classes painted as people expect them.
std::array<std::uint8_t, 3> paintOf(std::uint16_t label) {
  switch (label) {
    case 0: return {{150, 150, 150}};   // wall
    case 3: return {{140, 100, 70}};    // floor
    case 5: return {{200, 200, 230}};   // ceiling
    case 38: return {{230, 30, 30}};    // railing
    case 42: return {{240, 200, 60}};   // column
    default: return distinctColour(label);
  }
}

}  // namespace

CameraSim::CameraSim(const CameraOptions& o) : options_(o) {
  // One ray per pixel centre through the inverse of the radtan model, so rendering and
  // OpenCV's projectPoints agree exactly on which pixel a point falls in.
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(o.width) * o.height);
  for (int v = 0; v < o.height; ++v)
    for (int u = 0; u < o.width; ++u) pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
  const cv::Matx33d K(o.fx, 0, o.cx, 0, o.fy, o.cy, 0, 0, 1);
  std::vector<cv::Point2f> normalized;
  cv::undistortPoints(pixels, normalized, K, o.radtan, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-9));
  rays_C_.reserve(normalized.size());
  for (const auto& p : normalized) rays_C_.push_back(Eigen::Vector3f(p.x, p.y, 1.0f).normalized());
}

CameraCalibration CameraSim::calibration() const {
  CameraCalibration c;
  c.name = options_.name;
  c.topic = "/" + options_.name + "/image_raw";
  c.intrinsics.width = options_.width;
  c.intrinsics.height = options_.height;
  c.intrinsics.fx = options_.fx;
  c.intrinsics.fy = options_.fy;
  c.intrinsics.cx = options_.cx;
  c.intrinsics.cy = options_.cy;
  c.intrinsics.model = DistortionModel::RadTan;
  c.intrinsics.coeffs = options_.radtan;
  c.T_C_I = options_.T_C_I;
  return c;
}

RenderedFrame CameraSim::render(const RayCaster& caster, const Scene& scene, const ClassTable& classes,
                                const Trajectory& traj, double t, Timestamp epoch) const {
  const CameraOptions& o = options_;
  RenderedFrame f;
  f.stamp = epoch + fromSeconds(t);
  const Eigen::Isometry3d T_W_C = traj.at(t).T_W_I * o.T_C_I.inverse();
  const Eigen::Vector3f origin = T_W_C.translation().cast<float>();
  const Eigen::Matrix3f R = T_W_C.linear().cast<float>();
  const std::size_t n = rays_C_.size();
  std::vector<Hit> hits(n);
  std::vector<Eigen::Vector3f> dirs(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      dirs[i] = R * rays_C_[i];
      hits[i] = caster.cast(origin, dirs[i], 200.0f);
    }
  });
  f.image = cv::Mat(o.height, o.width, CV_8UC3, cv::Scalar(20, 20, 20));
  f.segments = cv::Mat(o.height, o.width, CV_32S, cv::Scalar(0));
  std::map<std::uint64_t, std::uint32_t> segment_of;
  std::vector<std::uint32_t> area;
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, 0.2f, 0.93f).normalized();
  for (std::size_t i = 0; i < n; ++i) {
    const Hit& h = hits[i];
    if (!h.hit()) continue;
    const int v = static_cast<int>(i) / o.width, u = static_cast<int>(i) % o.width;
    const std::uint16_t label = scene.tri_class[h.triangle];
    const std::uint32_t inst = scene.tri_instance[h.triangle];
    const ClassInfo* info = classes.find(label);
    const bool thing = info && info->is_thing;
    const std::uint64_t key = (static_cast<std::uint64_t>(label) << 32) | (thing ? inst : 0u);
    auto it = segment_of.find(key);
    if (it == segment_of.end()) {
      it = segment_of.emplace(key, static_cast<std::uint32_t>(segment_of.size() + 1)).first;
      f.segments_info.push_back(PanopticSegment{it->second, label, thing, 1.0f});
      area.push_back(0);
    }
    f.segments.at<std::int32_t>(v, u) = static_cast<std::int32_t>(it->second);
    ++area[it->second - 1];
    // Shading: Lambert plus ambient, a coarse procedural texture and a per-instance tint.
    const Eigen::Vector3f p = origin + dirs[i] * h.distance;
    const auto cell = (p / 0.25f).array().floor().cast<std::int64_t>();
    const double tex = uniform01(0x5eed, 9, static_cast<std::uint64_t>(cell.x() * 73856093 ^ cell.y() * 19349669 ^ cell.z() * 83492791));
    const float shade = (0.35f + 0.65f * std::abs(h.normal.dot(light))) * static_cast<float>(0.88 + 0.24 * tex) *
                        static_cast<float>(0.92 + 0.16 * uniform01(0x7ea1, 10, inst));
    const auto rgb = paintOf(label);
    cv::Vec3b& px = f.image.at<cv::Vec3b>(v, u);
    px = cv::Vec3b(cv::saturate_cast<std::uint8_t>(rgb[2] * shade), cv::saturate_cast<std::uint8_t>(rgb[1] * shade),
                   cv::saturate_cast<std::uint8_t>(rgb[0] * shade));
  }
  return f;
}

RenderedFrame imperfectMask(const RenderedFrame& truth, const std::vector<std::uint16_t>& scene_classes,
                            std::uint64_t seed, std::uint64_t frame_index) {
  enum Stream : std::uint64_t { kMiss = 11, kShape = 12, kRadius = 13, kWrong = 14, kPick = 15, kScore = 16 };
  RenderedFrame out = truth;
  out.segments = truth.segments.clone();
  const std::uint64_t base = frame_index * 100003;
  for (auto& s : out.segments_info) {
    const std::uint64_t key = base + s.id;
    const cv::Mat mine = out.segments == static_cast<int>(s.id);
    const int area = cv::countNonZero(mine);
    // Small objects are often missed altogether.
    if (area < 1500 && uniform01(seed, kMiss, key) < 0.3) {
      out.segments.setTo(0, mine);
      continue;
    }
    // Boundaries: most segments bleed a few pixels into their neighbours, some shrink.
    const double shape = uniform01(seed, kShape, key);
    const int radius = 1 + static_cast<int>(uniform01(seed, kRadius, key) * 4);
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
    if (shape < 0.6) {
      cv::Mat grown;
      cv::dilate(mine, grown, kernel);
      out.segments.setTo(static_cast<int>(s.id), grown & ~mine);
    } else if (shape < 0.75) {
      cv::Mat shrunk;
      cv::erode(mine, shrunk, kernel);
      out.segments.setTo(0, mine & ~shrunk);
    }
    // Occasionally the wrong class, with a lower score.
    if (scene_classes.size() > 1 && uniform01(seed, kWrong, key) < 0.05) {
      std::uint16_t other = s.category_id;
      for (int tries = 0; other == s.category_id && tries < 16; ++tries)
        other = scene_classes[static_cast<std::size_t>(uniform01(seed, kPick, key * 16 + static_cast<std::uint64_t>(tries)) * scene_classes.size())];
      s.category_id = other;
      s.score = static_cast<float>(0.3 + 0.3 * uniform01(seed, kScore, key));
    } else {
      s.score = static_cast<float>(0.55 + 0.44 * uniform01(seed, kScore, key));
    }
  }
  // Drop segments that no pixel carries any more.
  std::vector<PanopticSegment> kept;
  for (const auto& s : out.segments_info)
    if (cv::countNonZero(out.segments == static_cast<int>(s.id)) > 0) kept.push_back(s);
  out.segments_info = kept;
  return out;
}

}  // namespace semesh::sim
