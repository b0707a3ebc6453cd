#include "semesh/sim/simulator.hpp"

#include <chrono>
#include <fstream>
#include <set>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "semesh/sim/observed_surface.hpp"
#include "semesh/sim/recording_writer.hpp"
#include "semesh/log.hpp"

namespace semesh::sim {

namespace fs = boost::filesystem;

Eigen::Isometry3d simLidarExtrinsic() {
  // The LiDAR sits 12 cm above and 3 cm in front of the IMU, turned by 2 degrees in yaw
  // and 1 in pitch: small enough to look right, large enough that ignoring it shows.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitY())).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.03, 0.0, 0.12);
  return T;
}

Eigen::Isometry3d simCameraExtrinsic(int i) {
  // Camera i looks along the IMU's +x turned by i * 90 degrees about z; optical axes:
  // x right, y down, z forward.
  Eigen::Matrix3d R_I_C;
  R_I_C << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(i * M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T_I_C = Eigen::Isometry3d::Identity();
  T_I_C.linear() = turn * R_I_C;
  T_I_C.translation() = turn * Eigen::Vector3d(0.08, 0.0, -0.05);
  return T_I_C.inverse();
}

namespace {
TrajectoryOptions trajectoryOptions(const SimOptions& o) {
  TrajectoryOptions t = o.trajectory;
  t.duration_s = o.duration_s;
  t.seed = o.seed;
  return t;
}
}  // namespace

SimWorld::SimWorld(const SimOptions& o)
    : scene(buildScene(SceneOptions{o.scene, o.seed})), trajectory(scene, trajectoryOptions(o)), caster(scene) {}

SimSummary runSimulation(const SimOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  SimSummary sum;
  fs::create_directories(o.out_dir);
  const ClassTable classes = ClassTable::ade20k();
  const SimWorld world(o);
  const Scene& scene = world.scene;
  const Trajectory& traj = world.trajectory;
  const RayCaster& caster = world.caster;
  sum.scene_description = scene.description;
  sum.triangles = scene.triangles.size();
  const LidarSim lidar(o.lidar, simLidarExtrinsic());
  std::vector<CameraSim> cams;
  std::vector<CameraCalibration> calibs;
  for (int i = 0; i < o.cameras; ++i) {
    CameraOptions co = o.camera;
    co.name = "cam" + std::to_string(i);
    co.T_C_I = simCameraExtrinsic(i);
    co.phase_s = o.camera.phase_s + 0.011 * i;
    cams.emplace_back(co);
    calibs.push_back(cams.back().calibration());
  }
  const fs::path out(o.out_dir);
  RecordingWriter::writeCamchain((out / "camchain.yaml").string(), calibs);
  RecordingWriter::writeLidarImu((out / "lidar_imu.yaml").string(), simLidarExtrinsic());
  RecordingWriter::writeGroundTruthMesh((out / "gt_mesh.ply").string(), scene, classes);
  sum.gt_points = RecordingWriter::writeGroundTruthPoints((out / "gt_points.ply").string(), scene, o.gt_points_per_m2, o.seed);
  RecordingWriter::writeTrajectoryTum((out / "gt_trajectory.tum").string(), traj, o.imu.rate_hz, o.epoch);
  std::set<std::uint16_t> used(scene.tri_class.begin(), scene.tri_class.end());
  const std::vector<std::uint16_t> scene_classes(used.begin(), used.end());

  RecordingWriter writer(o.out_dir, o.image_format, o.write_images);
  writer.writeCategories("masks", classes);
  writer.writeCategories("masks_gt", classes);

  // Everything in time order: IMU samples, scans (start times), camera frames.
  struct Event {
    double t;
    int kind;  // 0 imu, 1 scan, 2 frame
    std::size_t index;
    int camera;
  };
  std::vector<Event> events;
  const std::vector<ImuSample> imu = simulateImu(traj, o.imu, o.epoch, o.seed);
  for (std::size_t i = 0; i < imu.size(); ++i) events.push_back({toSeconds(imu[i].stamp - o.epoch), 0, i, -1});
  const double period = 1.0 / o.lidar.rate_hz;
  for (std::size_t k = 0; (k + 1) * period <= o.duration_s + 1e-9; ++k) events.push_back({k * period, 1, k, -1});
  for (int c = 0; c < o.cameras; ++c) {
    const auto& co = cams[static_cast<std::size_t>(c)].options();
    for (std::size_t k = 0; co.phase_s + k / co.rate_hz <= o.duration_s; ++k) events.push_back({co.phase_s + k / co.rate_hz, 2, k, c});
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  std::size_t frame_counter = 0;
  ObservedSurface observed(o.observed_cell);
  for (const Event& e : events) {
    if (e.kind == 0) {
      writer.writeImu(imu[e.index]);
      ++sum.imu_samples;
    } else if (e.kind == 1) {
      const SimulatedScan s = lidar.scan(caster, scene, traj, e.t, o.epoch, o.seed, e.index);
      writer.writeScan(s);
      observed.add(s);
      for (const auto& t : s.truth) sum.lidar_points += t.range > 0 ? 1 : 0;
      ++sum.scans;
    } else {
      const CameraSim& cam = cams[static_cast<std::size_t>(e.camera)];
      const RenderedFrame f = cam.render(caster, scene, classes, traj, e.t, o.epoch);
      writer.writeFrame(calibs[static_cast<std::size_t>(e.camera)], f);
      writer.writeMask("masks_gt", cam.options().name, f);
      writer.writeMask("masks", cam.options().name, imperfectMask(f, scene_classes, o.seed, frame_counter++));
      ++sum.frames;
    }
  }
  writer.close();
  observed.write((out / "gt_observed.ply").string());
  sum.observed_points = observed.size();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json meta{{"scene", o.scene},
                      {"scene_description", scene.description},
                      {"seed", o.seed},
                      {"duration_s", o.duration_s},
                      {"lidar", {{"topic", kLidarTopic}, {"beams", o.lidar.beams}, {"columns", o.lidar.columns}, {"rate_hz", o.lidar.rate_hz}, {"range_noise", o.lidar.range_noise}}},
                      {"imu", {{"topic", kImuTopic}, {"rate_hz", o.imu.rate_hz}}},
                      {"cameras", o.cameras},
                      {"image_format", o.image_format},
                      {"epoch_ns", o.epoch},
                      {"scans", sum.scans},
                      {"frames", sum.frames},
                      {"observed_cell_m", o.observed_cell},
                      {"max_yaw_rate_deg_s", traj.maxYawRate() * 180 / M_PI},
                      {"walk_area", {scene.walk_min.x(), scene.walk_min.y(), scene.walk_max.x(), scene.walk_max.y()}}};
  std::ofstream((out / "recording.json").string()) << meta.dump(2) << "\n";
  return sum;
}

}  // namespace semesh::sim
