#include "semesh/sim/recording_writer.hpp"

#include <cstring>
#include <fstream>
#include <iomanip>
#include <set>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semesh/io/rosbag/bag_messages.hpp"
#include "rng.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/sim/simulator.hpp"

namespace semesh::sim {

namespace fs = boost::filesystem;

RecordingWriter::RecordingWriter(const std::string& out_dir, const std::string& image_format, bool write_images)
    : out_dir_(out_dir), image_format_(image_format), write_images_(write_images), bag_(std::make_unique<rosbag::Bag>()) {
  fs::create_directories(fs::path(out_dir) / "gt_labels");
  try {
    bag_->open((fs::path(out_dir) / "recording.bag").string(), rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw DataError((fs::path(out_dir) / "recording.bag").string(), std::string("cannot create the bag: ") + e.what());
  }
  bag_->setCompression(rosbag::compression::LZ4);
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (...) {
  }
}

void RecordingWriter::close() {
  if (bag_ && bag_->isOpen()) bag_->close();
}

void RecordingWriter::writeImu(const ImuSample& imu) {
  bag_->write(kImuTopic, rosio::toRosTime(imu.stamp), rosio::fromImu(imu, "imu"));
}

void RecordingWriter::writeScan(const SimulatedScan& s) {
  // The layout of Ouster's ROS driver (ouster_ros legacy PointOS1): NTU VIRAL's fields.
  sensor_msgs::PointCloud2 m;
  m.header.stamp = rosio::toRosTime(s.stamp);
  m.header.frame_id = "os_lidar";
  m.height = static_cast<std::uint32_t>(s.beams);
  m.width = static_cast<std::uint32_t>(s.columns);
  m.point_step = 48;
  m.row_step = m.point_step * m.width;
  m.is_dense = false;
  m.is_bigendian = false;
  auto field = [&](const char* name, std::uint32_t offset, std::uint8_t type) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = type;
    f.count = 1;
    m.fields.push_back(f);
  };
  field("x", 0, FLOAT32);
  field("y", 4, FLOAT32);
  field("z", 8, FLOAT32);
  field("intensity", 16, FLOAT32);
  field("t", 20, UINT32);
  field("reflectivity", 24, UINT16);
  field("ring", 26, UINT8);
  field("noise", 28, UINT16);
  field("range", 32, UINT32);
  m.data.assign(static_cast<std::size_t>(m.row_step) * m.height, 0);
  for (int r = 0; r < s.beams; ++r)
    for (int c = 0; c < s.columns; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * s.columns + c;
      std::uint8_t* p = m.data.data() + i * m.point_step;
      const Eigen::Vector3f& q = s.points[i];
      std::memcpy(p + 0, &q.x(), 4);
      std::memcpy(p + 4, &q.y(), 4);
      std::memcpy(p + 8, &q.z(), 4);
      std::memcpy(p + 16, &s.intensity[i], 4);
      std::memcpy(p + 20, &s.t_ns[i], 4);
      const std::uint16_t refl = static_cast<std::uint16_t>(std::min(65535.0f, s.intensity[i] * 100.0f));
      std::memcpy(p + 24, &refl, 2);
      p[26] = static_cast<std::uint8_t>(r);
      const std::uint32_t range_mm = static_cast<std::uint32_t>(std::lround(q.norm() * 1000.0f));
      std::memcpy(p + 32, &range_mm, 4);
    }
  bag_->write(kLidarTopic, m.header.stamp, m);
  // Ground truth per point, in the cloud's order: u16 class, u16 0, u32 instance, f32 range.
  std::ofstream gt((fs::path(out_dir_) / "gt_labels" / (std::to_string(s.stamp) + ".bin")).string(), std::ios::binary);
  for (const auto& t : s.truth) {
    const std::uint16_t pad = 0;
    gt.write(reinterpret_cast<const char*>(&t.label), 2);
    gt.write(reinterpret_cast<const char*>(&pad), 2);
    gt.write(reinterpret_cast<const char*>(&t.instance), 4);
    gt.write(reinterpret_cast<const char*>(&t.range), 4);
  }
  if (!gt) throw DataError(out_dir_, "cannot write ground-truth labels");
}

void RecordingWriter::writeFrame(const CameraCalibration& cam, const RenderedFrame& f) {
  const ros::Time stamp = rosio::toRosTime(f.stamp);
  if (image_format_ == "raw") {
    sensor_msgs::Image m;
    m.header.stamp = stamp;
    m.header.frame_id = cam.name;
    m.height = static_cast<std::uint32_t>(f.image.rows);
    m.width = static_cast<std::uint32_t>(f.image.cols);
    m.encoding = "rgb8";
    m.step = m.width * 3;
    cv::Mat rgb;
    cv::cvtColor(f.image, rgb, cv::COLOR_BGR2RGB);
    m.data.assign(rgb.data, rgb.data + rgb.total() * 3);
    bag_->write(cam.topic, stamp, m);
    if (write_images_) writeImageFile(cam.name, f.stamp, ".png", f.image);
  } else {
    sensor_msgs::CompressedImage m;
    m.header.stamp = stamp;
    m.header.frame_id = cam.name;
    m.format = "jpeg";
    std::vector<std::uint8_t> buf;
    cv::imencode(".jpg", f.image, buf, {cv::IMWRITE_JPEG_QUALITY, 92});
    m.data = buf;
    bag_->write(cam.topic + "/compressed", stamp, m);
    if (write_images_) writeEncodedFile(cam.name, f.stamp, ".jpg", buf);
  }
}

void RecordingWriter::writeEncodedFile(const std::string& camera, Timestamp stamp, const std::string& ext,
                                       const std::vector<std::uint8_t>& bytes) const {
  const fs::path dir = fs::path(out_dir_) / "images" / camera;
  fs::create_directories(dir);
  const std::string path = (dir / (std::to_string(stamp) + ext)).string();
  std::ofstream file(path, std::ios::binary);
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!file) throw DataError(path, "cannot write the image");
}

void RecordingWriter::writeImageFile(const std::string& camera, Timestamp stamp, const std::string& ext, const cv::Mat& bgr) const {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(ext, bgr, buf)) throw DataError(out_dir_, "cannot encode a camera image as " + ext);
  writeEncodedFile(camera, stamp, ext, buf);
}

void RecordingWriter::writeMask(const std::string& folder, const std::string& camera, const RenderedFrame& mask) {
  const fs::path dir = fs::path(out_dir_) / folder / camera;
  fs::create_directories(dir);
  // COCO panoptic: id = R + 256 G + 256^2 B. OpenCV stores B, G, R.
  cv::Mat png(mask.segments.rows, mask.segments.cols, CV_8UC3);
  std::map<std::uint32_t, std::uint32_t> area;
  for (int v = 0; v < png.rows; ++v)
    for (int u = 0; u < png.cols; ++u) {
      const auto id = static_cast<std::uint32_t>(mask.segments.at<std::int32_t>(v, u));
      png.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<std::uint8_t>(id >> 16), static_cast<std::uint8_t>(id >> 8), static_cast<std::uint8_t>(id));
      if (id) ++area[id];
    }
  const std::string stem = std::to_string(mask.stamp);
  if (!cv::imwrite((dir / (stem + ".png")).string(), png)) throw DataError(dir.string(), "cannot write mask " + stem + ".png");
  nlohmann::json segs = nlohmann::json::array();
  for (const auto& s : mask.segments_info)
    segs.push_back({{"id", s.id}, {"category_id", s.category_id}, {"isthing", s.is_thing ? 1 : 0}, {"score", s.score}, {"area", area[s.id]}});
  std::ofstream((dir / (stem + ".json")).string()) << nlohmann::json{{"segments_info", segs}}.dump(1) << "\n";
}

void RecordingWriter::writeCategories(const std::string& folder, const ClassTable& classes) {
  // The whole label space, as panoptic models ship it, not only the classes in the scene.
  nlohmann::json cats = nlohmann::json::array();
  for (const auto& c : classes.all()) {
    cats.push_back({{"id", c.id}, {"name", c.name}, {"isthing", c.is_thing ? 1 : 0}, {"color", {c.rgb[0], c.rgb[1], c.rgb[2]}}});
  }
  fs::create_directories(fs::path(out_dir_) / folder);
  std::ofstream((fs::path(out_dir_) / folder / "categories.json").string()) << cats.dump(1) << "\n";
}

namespace {
std::string matrixRows(const Eigen::Matrix4d& m, const std::string& indent) {
  std::ostringstream os;
  os << std::setprecision(17);
  for (int r = 0; r < 4; ++r) os << indent << "- [" << m(r, 0) << ", " << m(r, 1) << ", " << m(r, 2) << ", " << m(r, 3) << "]\n";
  return os.str();
}
}  // namespace

void RecordingWriter::writeCamchain(const std::string& path, const std::vector<CameraCalibration>& cams) {
  std::ofstream out(path);
  out << std::setprecision(17) << "# Kalibr camchain of the simulated rig (written by semesh sim)\n";
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const auto& c = cams[i];
    out << "cam" << i << ":\n  camera_model: pinhole\n  T_cam_imu:\n" << matrixRows(c.T_C_I.matrix(), "  ");
    out << "  intrinsics: [" << c.intrinsics.fx << ", " << c.intrinsics.fy << ", " << c.intrinsics.cx << ", " << c.intrinsics.cy << "]\n";
    out << "  distortion_model: radtan\n  distortion_coeffs: [";
    for (std::size_t k = 0; k < c.intrinsics.coeffs.size(); ++k) out << (k ? ", " : "") << c.intrinsics.coeffs[k];
    out << "]\n  resolution: [" << c.intrinsics.width << ", " << c.intrinsics.height << "]\n";
    out << "  timeshift_cam_imu: 0.0\n  rostopic: " << c.topic << "\n";
  }
  if (!out) throw DataError(path, "cannot write the camchain");
}

void RecordingWriter::writeLidarImu(const std::string& path, const Eigen::Isometry3d& T_I_L) {
  std::ofstream out(path);
  out << "# LiDAR to IMU of the simulated rig (written by semesh sim)\nT_imu_lidar:\n" << matrixRows(T_I_L.matrix(), "");
  if (!out) throw DataError(path, "cannot write the LiDAR-IMU extrinsic");
}

void RecordingWriter::writeGroundTruthMesh(const std::string& path, const Scene& scene, const ClassTable& classes) {
  SemanticMesh m;
  m.vertices.resize(scene.vertices.size());
  for (std::size_t t = 0; t < scene.triangles.size(); ++t) {
    const Eigen::Vector3f n = (scene.vertices[scene.triangles[t][1]] - scene.vertices[scene.triangles[t][0]])
                                  .cross(scene.vertices[scene.triangles[t][2]] - scene.vertices[scene.triangles[t][0]])
                                  .normalized();
    const auto rgb = classes.colourOf(scene.tri_class[t]);
    for (int k = 0; k < 3; ++k) {
      MeshVertex& v = m.vertices[static_cast<std::size_t>(scene.triangles[t][k])];
      const Eigen::Vector3f& p = scene.vertices[static_cast<std::size_t>(scene.triangles[t][k])];
      v.x = p.x();
      v.y = p.y();
      v.z = p.z();
      v.normal_x = n.x();
      v.normal_y = n.y();
      v.normal_z = n.z();
      v.r = rgb[0];
      v.g = rgb[1];
      v.b = rgb[2];
      v.label = scene.tri_class[t];
      v.instance = scene.tri_instance[t];
      v.s_sem = v.s_geom = 0.0f;
    }
    m.faces.push_back({static_cast<std::uint32_t>(scene.triangles[t][0]), static_cast<std::uint32_t>(scene.triangles[t][1]),
                       static_cast<std::uint32_t>(scene.triangles[t][2])});
    m.face_label.push_back(scene.tri_class[t]);
    m.face_instance.push_back(scene.tri_instance[t]);
  }
  writeSemanticMeshPly(path, m);
}

std::size_t RecordingWriter::writeGroundTruthPoints(const std::string& path, const Scene& scene, double per_m2, std::uint64_t seed) {
  std::vector<double> cdf;
  double total = 0;
  for (const auto& t : scene.triangles) {
    total += 0.5 * (scene.vertices[t[1]] - scene.vertices[t[0]]).cross(scene.vertices[t[2]] - scene.vertices[t[0]]).norm();
    cdf.push_back(total);
  }
  const std::size_t n = static_cast<std::size_t>(total * per_m2);
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.comment("semesh sim ground truth: area-uniform surface samples with class label and instance");
  w.element("vertex", n);
  w.property(T::Float, "x");
  w.property(T::Float, "y");
  w.property(T::Float, "z");
  w.property(T::UShort, "label");
  w.property(T::UInt, "instance");
  w.beginData();
  for (std::size_t i = 0; i < n; ++i) {
    const double pick = uniform01(seed, 21, i) * total;
    const std::size_t t = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin());
    const auto& tri = scene.triangles[std::min(t, scene.triangles.size() - 1)];
    double a = uniform01(seed, 22, i), b = uniform01(seed, 23, i);
    if (a + b > 1) {
      a = 1 - a;
      b = 1 - b;
    }
    const Eigen::Vector3f p = scene.vertices[tri[0]] + static_cast<float>(a) * (scene.vertices[tri[1]] - scene.vertices[tri[0]]) +
                              static_cast<float>(b) * (scene.vertices[tri[2]] - scene.vertices[tri[0]]);
    w.put(p.x());
    w.put(p.y());
    w.put(p.z());
    w.put(scene.tri_class[std::min(t, scene.triangles.size() - 1)]);
    w.put(scene.tri_instance[std::min(t, scene.triangles.size() - 1)]);
  }
  w.close();
  return n;
}

void RecordingWriter::writeTrajectoryTum(const std::string& path, const Trajectory& traj, double rate_hz, Timestamp epoch) {
  std::ofstream out(path);
  out << "# ground truth T_W_I (IMU frame in world): timestamp_s tx ty tz qx qy qz qw\n" << std::fixed;
  const std::size_t n = static_cast<std::size_t>(std::floor(traj.duration() * rate_hz)) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i / rate_hz;
    const auto s = traj.at(t);
    const Eigen::Quaterniond q(s.T_W_I.linear());
    const Eigen::Vector3d p = s.T_W_I.translation();
    out << std::setprecision(9) << toSeconds(epoch + fromSeconds(t)) << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' '
        << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  if (!out) throw DataError(path, "cannot write the trajectory");
}

}  // namespace semesh::sim
