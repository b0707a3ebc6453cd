#pragma once
// Writing a simulated recording: bag messages, panoptic masks, calibration, ground truth.
#include <memory>
#include <string>
#include <vector>

#include "semesh/sim/scene.hpp"
#include "semesh/sim/sensors.hpp"

namespace rosbag {
class Bag;
}

namespace semesh::sim {

class RecordingWriter {
 public:
  /// write_images: also store each frame's encoded image in images/<camera>/.
  RecordingWriter(const std::string& out_dir, const std::string& image_format, bool write_images = false);
  ~RecordingWriter();

  void writeImu(const ImuSample& imu);
  void writeScan(const SimulatedScan& scan);
  void writeFrame(const CameraCalibration& camera, const RenderedFrame& frame);
  /// COCO panoptic PNG + JSON in `folder`/<camera>/<stamp_ns>.{png,json}.
  void writeMask(const std::string& folder, const std::string& camera, const RenderedFrame& mask);
  void writeCategories(const std::string& folder, const ClassTable& classes);
  void close();

  static void writeCamchain(const std::string& path, const std::vector<CameraCalibration>& cams);
  static void writeLidarImu(const std::string& path, const Eigen::Isometry3d& T_I_L);
  static void writeGroundTruthMesh(const std::string& path, const Scene& scene, const ClassTable& classes);
  /// Area-uniform samples of the scene surface; returns how many.
  static std::size_t writeGroundTruthPoints(const std::string& path, const Scene& scene, double per_m2, std::uint64_t seed);
  static void writeTrajectoryTum(const std::string& path, const Trajectory& traj, double rate_hz, Timestamp epoch);

 private:
  void writeEncodedFile(const std::string& camera, Timestamp stamp, const std::string& ext, const std::vector<std::uint8_t>& bytes) const;
  void writeImageFile(const std::string& camera, Timestamp stamp, const std::string& ext, const cv::Mat& bgr) const;
  std::string out_dir_, image_format_;
  bool write_images_ = false;
  std::unique_ptr<rosbag::Bag> bag_;
};

}  // namespace semesh::sim
