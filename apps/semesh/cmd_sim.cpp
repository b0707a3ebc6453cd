// `semesh sim`: a simulated recording with exact ground truth.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "semesh/log.hpp"
#include "semesh/sim/simulator.hpp"

namespace semesh::cli {

namespace {

int runSim(const sim::SimOptions& o) {
  logInfo("simulating " + std::to_string(o.duration_s) + " s of '" + o.scene + "' (seed " + std::to_string(o.seed) + ") into " + o.out_dir);
  const sim::SimSummary s = sim::runSimulation(o);
  std::cout << "semesh sim: " << s.scene_description << ", " << s.triangles << " triangles\n"
            << "  " << s.scans << " scans (" << s.lidar_points << " returns), " << s.imu_samples << " IMU samples, "
            << s.frames << " camera frames, " << s.gt_points << " ground-truth points, "
            << s.observed_points << " observed (gt_observed.ply)\n"
            << "  written to " << o.out_dir << " in " << s.seconds << " s\n";
  return kOk;
}

}  // namespace

void addSimCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<sim::SimOptions>();
  CLI::App* cmd = app.add_subcommand("sim", "write a simulated recording with exact ground truth");
  cmd->add_option("--scene", o->scene, "the scene")->check(CLI::IsMember({"hall"}))->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "recording length in seconds")->check(finiteIn(0.2, 7200))->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed (a whole number)")->check(wholeIn(0, 1e15))->capture_default_str();
  cmd->add_option("--out", o->out_dir, "output folder")->capture_default_str();
  cmd->add_option("--beams", o->lidar.beams, "LiDAR beams")->check(CLI::IsMember({16, 32, 64}))->capture_default_str();
  cmd->add_option("--columns", o->lidar.columns, "LiDAR columns per revolution")->check(wholeIn(16, 8192))->capture_default_str();
  cmd->add_option("--range-noise", o->lidar.range_noise, "LiDAR range noise, 1 sigma in metres")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--cameras", o->cameras, "cameras, each turned 90 degrees from the previous")->check(wholeIn(0, 4))->capture_default_str();
  cmd->add_option("--camera-phase", o->camera.phase_s, "camera capture offset from the LiDAR scan start in seconds")
      ->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--image-format", o->image_format, "jpeg (CompressedImage) or raw (Image rgb8)")
      ->check(CLI::IsMember({"jpeg", "raw"}))->capture_default_str();
  cmd->add_option("--speed", o->trajectory.speed, "mean walking speed in m/s")->check(finiteIn(0.1, 3))->capture_default_str();
  cmd->add_option("--sway-deg", o->trajectory.sway_deg, "head-turn amplitude in degrees (60 gives ~170 deg/s turns)")
      ->check(finiteIn(0, 90))->capture_default_str();
  cmd->add_option("--sway-freq", o->trajectory.sway_frequency, "head turns per second")->check(finiteIn(0, 3))->capture_default_str();
  cmd->add_option("--gt-density", o->gt_points_per_m2, "ground-truth surface samples per m^2")->check(finiteIn(0, 100000))->capture_default_str();
  cmd->add_option("--observed-cell", o->observed_cell, "gt_observed.ply keeps one noise-free LiDAR hit per cell of this edge in metres")
      ->check(finiteIn(0.001, 10))->capture_default_str();
  cmd->add_flag("--write-images", o->write_images, "also write each camera image to images/<camera>/<stamp_ns>.jpg (training data for tools/segmodel)");
  cmd->callback([&action, o] { action = [o] { return runSim(*o); }; });
}

}  // namespace semesh::cli
