#pragma once
// A small simulated recording shared by the tests of one executable (made once).
#include <string>

#include "semesh/sim/simulator.hpp"
#include "test_support.hpp"

namespace semesh::test {

struct SimRecording {
  sim::SimOptions options;
  std::string dir;
  std::string file(const std::string& name) const { return dir + "/" + name; }
};

/// 2 s of the hall, 16 x 512 LiDAR, one 320x240 camera with raw images.
inline sim::SimOptions smallSimOptions(const std::string& out) {
  sim::SimOptions o;
  o.out_dir = out;
  o.seed = 3;
  o.duration_s = 2.0;
  o.lidar.beams = 16;
  o.lidar.columns = 512;
  o.camera.width = 320;
  o.camera.height = 240;
  o.camera.fx = o.camera.fy = 190;
  o.camera.cx = 160;
  o.camera.cy = 120;
  o.image_format = "raw";
  o.gt_points_per_m2 = 400;  // dense enough for nearest-sample distances in the mesh check
  return o;
}

inline const SimRecording& smallRecording() {
  static TempDir dir;
  static SimRecording rec = [] {
    SimRecording r;
    r.dir = dir.file("rec");
    r.options = smallSimOptions(r.dir);
    sim::runSimulation(r.options);
    return r;
  }();
  return rec;
}

/// A pipeline on `rec` with ground-truth poses, no cameras, a semantic_tsdf at 0.1 m and
/// marching cubes: the base of the tests that only need a mesh.
inline std::string groundTruthPoseMeshPipeline(const SimRecording& rec) {
  return "calibration: {camchain: " + rec.file("camchain.yaml") + ", lidar_imu: " + rec.file("lidar_imu.yaml") + "}\n"
         "source: {plugin: rosbag, path: " + rec.file("recording.bag") +
         ", topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: []}}\n"
         "odometry: {plugin: trajectory_file, path: " + rec.file("gt_trajectory.tum") + "}\n"
         "map: {voxel_size: 0.1}\n"
         "integrator: {plugin: semantic_tsdf}\n"
         "mesher: {plugin: marching_cubes}\n";
}

}  // namespace semesh::test
