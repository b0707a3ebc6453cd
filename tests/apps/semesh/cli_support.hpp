#pragma once
// What the command-line tests share: the semesh command as they start it (with the test
// plugins on its path), and a small pipeline for runs on a simulated recording.
#include <string>

namespace semesh::test {

/// The shell command `semesh ARGS`, the test plugins findable.
inline std::string cli(const std::string& args) {
  return std::string("SEMESH_PLUGIN_PATH='") + SEMESH_TEST_PLUGIN_DIR + "' '" + SEMESH_CLI + "' " + args;
}

/// Ground-truth poses, LiDAR only, a coarse map: a run of a 2 s recording (the pipeline
/// variable `recording`) takes a second.
inline const char* const kLidarOnlyPipeline =
    "vars: {recording: nowhere}\n"
    "calibration: {lidar_imu: ${recording}/lidar_imu.yaml}\n"
    "source: {plugin: rosbag, path: ${recording}/recording.bag, topics: {lidar: /os_cloud_node/points}, lidar_only: true}\n"
    "odometry: {plugin: trajectory_file, path: ${recording}/gt_trajectory.tum}\n"
    "map: {voxel_size: 0.2}\n"
    "integrator: {plugin: semantic_tsdf}\n"
    "mesher: {plugin: marching_cubes}\n"
    "exporters: [{plugin: ply}]\n";

}  // namespace semesh::test
