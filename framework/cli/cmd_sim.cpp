#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <functional>

#include "commands.hpp"
#include "semesh/log.hpp"
#include "simulator.hpp"

namespace semesh::cli {

namespace {

const char* kSimUsage =
    "usage: semesh sim [--scene hall] [--duration S] [--seed N] [--out DIR] [options]\n"
    "  --beams N            LiDAR beams (16, 32, 64; default 32)\n"
    "  --columns N          LiDAR columns per revolution (default 1024)\n"
    "  --range-noise M      LiDAR range noise, 1 sigma in metres (default 0.01)\n"
    "  --cameras N          cameras, each turned 90 degrees from the previous (default 1)\n"
    "  --camera-phase S     camera capture offset from the LiDAR scan start (default 0.03)\n"
    "  --image-format F     jpeg (CompressedImage, default) or raw (Image rgb8)\n"
    "  --speed V            mean walking speed in m/s (default 1.0)\n"
    "  --sway-deg D         head-turn amplitude in degrees (default 8; 60 gives ~170 deg/s turns)\n"
    "  --sway-freq F        head turns per second (default 0.25)\n"
    "  --gt-density D       ground-truth surface samples per m^2 (default 400)\n"
    "  --write-images       also write each camera image to images/<camera>/<stamp_ns>.jpg\n"
    "                       (training data for tools/segmodel)\n";

}  // namespace

int cmdSim(const Args& args) {
  sim::SimOptions o;
  std::map<std::string, std::function<void(const std::string&)>> opts;
  auto number = [](const std::string& flag, const std::string& v, double lo, double hi) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || x < lo || x > hi)
      throw std::invalid_argument(flag + " takes a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
    return x;
  };
  opts["--scene"] = [&](const std::string& v) { o.scene = v; };
  opts["--duration"] = [&](const std::string& v) { o.duration_s = number("--duration", v, 0.2, 7200); };
  opts["--seed"] = [&](const std::string& v) { o.seed = static_cast<std::uint64_t>(number("--seed", v, 0, 1e15)); };
  opts["--out"] = [&](const std::string& v) { o.out_dir = v; };
  opts["--beams"] = [&](const std::string& v) { o.lidar.beams = static_cast<int>(number("--beams", v, 1, 256)); };
  opts["--columns"] = [&](const std::string& v) { o.lidar.columns = static_cast<int>(number("--columns", v, 16, 8192)); };
  opts["--range-noise"] = [&](const std::string& v) { o.lidar.range_noise = number("--range-noise", v, 0, 1); };
  opts["--cameras"] = [&](const std::string& v) { o.cameras = static_cast<int>(number("--cameras", v, 0, 4)); };
  opts["--camera-phase"] = [&](const std::string& v) { o.camera.phase_s = number("--camera-phase", v, 0, 1); };
  opts["--image-format"] = [&](const std::string& v) {
    if (v != "jpeg" && v != "raw") throw std::invalid_argument("--image-format is jpeg or raw, got '" + v + "'");
    o.image_format = v;
  };
  opts["--speed"] = [&](const std::string& v) { o.trajectory.speed = number("--speed", v, 0.1, 3); };
  opts["--sway-deg"] = [&](const std::string& v) { o.trajectory.sway_deg = number("--sway-deg", v, 0, 90); };
  opts["--sway-freq"] = [&](const std::string& v) { o.trajectory.sway_frequency = number("--sway-freq", v, 0, 3); };
  opts["--gt-density"] = [&](const std::string& v) { o.gt_points_per_m2 = number("--gt-density", v, 0, 100000); };
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--help" || args[i] == "-h") {
      std::fputs(kSimUsage, stdout);
      return kOk;
    }
    if (args[i] == "--write-images") {
      o.write_images = true;
      continue;
    }
    auto it = opts.find(args[i]);
    if (it == opts.end() || i + 1 >= args.size()) {
      std::fprintf(stderr, "semesh sim: %s '%s'\n%s", it == opts.end() ? "unknown option" : "missing value for", args[i].c_str(), kSimUsage);
      return kUsage;
    }
    try {
      it->second(args[++i]);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "semesh sim: %s\n", e.what());
      return kUsage;
    }
  }
  logInfo("simulating " + std::to_string(o.duration_s) + " s of '" + o.scene + "' (seed " + std::to_string(o.seed) + ") into " + o.out_dir);
  const sim::SimSummary s = sim::runSimulation(o);
  std::cout << "semesh sim: " << s.scene_description << ", " << s.triangles << " triangles\n"
            << "  " << s.scans << " scans (" << s.lidar_points << " returns), " << s.imu_samples << " IMU samples, "
            << s.frames << " camera frames, " << s.gt_points << " ground-truth points\n"
            << "  written to " << o.out_dir << " in " << s.seconds << " s\n";
  return kOk;
}

}  // namespace semesh::cli
