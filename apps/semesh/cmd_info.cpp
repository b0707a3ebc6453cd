// semesh info: what a recording holds (topics, types, counts, rates, time span, point
// fields with the per-point time and ring they give, image sizes and encodings), and with
// --pipeline what that pipeline will read from it.
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include <boost/filesystem.hpp>

#include "commands.hpp"
#include "info_folder.hpp"
#include "semesh/calibration.hpp"
#include "semesh/errors.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/plugin_registry.hpp"
#include "semesh/io/rosbag/bag_summary.hpp"
#include "semesh/util/kitti_sequence.hpp"
#include "semesh/util/trajectory.hpp"

namespace semesh::cli {

namespace {

using rosio::BagSummary;
using rosio::TopicSummary;

double seconds(Timestamp t) { return static_cast<double>(t) / kNsPerSecond; }

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

nlohmann::json topicJson(const TopicSummary& t) {
  nlohmann::json j = {{"name", t.name}, {"type", t.type}, {"messages", t.messages}, {"first_s", seconds(t.first)},
                      {"last_s", seconds(t.last)}, {"rate_hz", t.rate()}};
  if (!t.fields.empty())
    j["cloud"] = {{"width", t.width}, {"height", t.height}, {"fields", t.fields}, {"point_time", t.time_convention}, {"ring", t.ring_field}};
  if (!t.encoding.empty()) j["image"] = {{"width", t.image_width}, {"height", t.image_height}, {"encoding", t.encoding}};
  return j;
}

void printBag(const BagSummary& s) {
  std::cout << s.path << ": ROS1 bag, " << fixed(static_cast<double>(s.bytes) / 1e6, 1) << " MB, " << fixed(seconds(s.end - s.begin), 2)
            << " s (" << fixed(seconds(s.begin), 3) << " to " << fixed(seconds(s.end), 3) << "), " << s.topics.size() << " topics\n";
  for (const TopicSummary& t : s.topics) {
    std::cout << "  " << t.name << "  " << t.type << "  " << t.messages << " messages";
    if (t.rate() > 0) std::cout << ", " << fixed(t.rate(), 1) << " Hz";
    std::cout << "\n";
    if (!t.fields.empty()) {
      std::cout << "      " << t.width << " x " << t.height << " points; fields";
      for (const auto& f : t.fields) std::cout << " " << f;
      std::cout << "\n      per-point time: " << (t.time_convention.empty() ? "none (point_time: azimuth or none)" : t.time_convention)
                << "; ring: " << (t.ring_field.empty() ? "none" : t.ring_field) << "\n";
    }
    if (!t.encoding.empty()) std::cout << "      " << t.image_width << " x " << t.image_height << ", " << t.encoding << "\n";
  }
}

/// A stage's parameters as its plugin reads them (defaults filled in).
ParamSet stageParams(const PipelineConfig& cfg, StageKind kind, const PluginRegistry& registry) {
  const StageConfig& sc = *cfg.stagesOf(kind).front();
  const PluginInfo& info = registry.require(sc.plugin, sc.kind, sc.plugin_where.file.empty() ? sc.where : sc.plugin_where);
  return ParamSet::validate(info.schema, sc.params, sc.path, sc.where);
}

std::vector<std::string> topicList(const YAML::Node& n) {
  std::vector<std::string> out;
  if (!n || n.IsNull()) return out;
  if (n.IsScalar()) out.push_back(n.Scalar());
  else if (n.IsSequence())
    for (const auto& x : n) out.push_back(x.as<std::string>());
  return out;
}

const TopicSummary* findTopic(const BagSummary& s, const std::string& name) {
  for (const TopicSummary& t : s.topics)
    if (t.name == name) return &t;
  return nullptr;
}

/// How many of the scan stamps the pipeline's trajectory file covers (trajectory_file
/// odometry: a scan outside its span has no pose and is skipped); null for other odometry.
nlohmann::json trajectoryCoverage(const PipelineConfig& cfg, const PluginRegistry& registry, const std::vector<Timestamp>& scans,
                                  const std::string& scans_name) {
  if (cfg.stagesOf(StageKind::Odometry).empty() || cfg.stagesOf(StageKind::Odometry).front()->plugin != "trajectory_file") return nullptr;
  const ParamSet odo = stageParams(cfg, StageKind::Odometry, registry);
  const std::string format = odo.getString("format");
  std::string times = odo.getPath("times");
  if (times.empty()) times = kittiFileBeside(odo.getPath("path"), "times.txt");  // as trajectory_file does
  const auto poses = readTrajectory(odo.getPath("path"),
                                    format == "kitti" ? TrajectoryFormat::Kitti : format == "tum" ? TrajectoryFormat::Tum : TrajectoryFormat::Auto,
                                    times, "odometry.times");
  const Timestamp offset = static_cast<Timestamp>(odo.getDouble("time_offset") * kNsPerSecond);
  const Timestamp first = poses.front().stamp + offset, last = poses.back().stamp + offset;
  std::size_t covered = 0;
  for (const Timestamp t : scans) covered += t >= first && t <= last;
  std::cout << "  trajectory " << odo.getPath("path") << ": " << poses.size() << " poses, " << fixed(seconds(first), 3) << " to "
            << fixed(seconds(last), 3) << " s; covers " << covered << " of " << scans.size() << " scans of " << scans_name << "\n";
  return {{"poses", poses.size()}, {"first_s", seconds(first)}, {"last_s", seconds(last)}, {"scans_covered", covered}, {"scans", scans.size()}};
}

/// What the pipeline's rosbag source, trajectory file and calibration make of the bag.
nlohmann::json pipelineView(const std::string& pipeline, const PipelineConfig& cfg, const BagSummary& s) {
  PluginRegistry registry;
  nlohmann::json j = {{"pipeline", pipeline}};
  std::cout << "with " << pipeline << ":\n";
  if (cfg.stagesOf(StageKind::DataSource).empty() || cfg.stagesOf(StageKind::DataSource).front()->plugin != "rosbag") {
    std::cout << "  its source is not a rosbag source: nothing more to say\n";
    return j;
  }
  const ParamSet src = stageParams(cfg, StageKind::DataSource, registry);
  const YAML::Node topics = src.getYaml("topics");
  auto reads = [&](const char* role, const std::vector<std::string>& names) {
    for (const std::string& n : names) {
      const TopicSummary* t = findTopic(s, n);
      std::cout << "  " << role << " " << n << ": " << (t ? std::to_string(t->messages) + " messages" : "NOT IN THE BAG") << "\n";
      j["reads"].push_back({{"role", role}, {"topic", n}, {"in_bag", t != nullptr}, {"messages", t ? t->messages : 0}});
    }
  };
  const std::vector<std::string> lidars = topicList(topics["lidar"]), cameras = topicList(topics["cameras"]);
  reads("lidar", lidars);
  reads("imu", topicList(topics["imu"]));
  reads("camera", cameras);
  // The calibration's camera for each camera topic, as the rosbag source picks it.
  if (!cfg.camchain_file.empty() && !cameras.empty()) {
    const Calibration calib = loadCalibration(cfg.camchain_file, "");
    for (std::size_t i = 0; i < cameras.size(); ++i) {
      const std::size_t index = calib.cameraForTopic(cameras[i], i);
      const bool found = index < calib.cameras.size();
      const std::string name = found ? calib.cameras[index].name : "";
      std::cout << "  camera " << cameras[i] << ": "
                << (found ? "calibrated as " + name + " of " + cfg.camchain_file + " (rostopic " +
                               (calib.cameras[index].topic.empty() ? std::string("none: by position") : calib.cameras[index].topic) + ")"
                          : "no calibration (" + cfg.camchain_file + " has " + std::to_string(calib.cameras.size()) + " cameras)")
                << "\n";
      j["cameras_calibrated"][cameras[i]] = name;
    }
  }
  if (!lidars.empty()) {
    const nlohmann::json coverage = trajectoryCoverage(cfg, registry, rosio::messageTimes(s.path, lidars.front()), lidars.front());
    if (!coverage.is_null()) j["trajectory"] = coverage;
  }
  return j;
}

int info(const std::string& recording, const std::string& pipeline, const std::string& json_out) {
  // The pipeline first: a typo in it is said before a page of topics.
  std::optional<PipelineConfig> cfg;
  if (!pipeline.empty()) cfg = loadPipelineConfig(pipeline, {});
  if (boost::filesystem::is_directory(recording)) {
    nlohmann::json j = folderInfo(recording);
    j["path"] = recording;
    if (cfg) {
      PluginRegistry registry;
      std::cout << "with " << pipeline << ":\n";
      j["pipeline"] = {{"pipeline", pipeline}};
      const nlohmann::json coverage = trajectoryCoverage(*cfg, registry, folderScanStamps(recording), recording);
      if (coverage.is_null()) std::cout << "  its odometry is not a trajectory file: nothing more to say\n";
      else j["pipeline"]["trajectory"] = coverage;
    }
    if (!json_out.empty()) {
      std::ofstream out(json_out);
      if (!(out << j.dump(2) << "\n")) throw DataError(json_out, "cannot be written");
    }
    return kOk;
  }
  const BagSummary s = rosio::summarizeBag(recording);
  printBag(s);
  nlohmann::json j = {{"path", s.path}, {"bytes", s.bytes}, {"begin_s", seconds(s.begin)}, {"end_s", seconds(s.end)},
                      {"topics", nlohmann::json::array()}};
  for (const TopicSummary& t : s.topics) j["topics"].push_back(topicJson(t));
  if (cfg) j["pipeline"] = pipelineView(pipeline, *cfg, s);
  if (!json_out.empty()) {
    std::ofstream out(json_out);
    if (!(out << j.dump(2) << "\n")) throw DataError(json_out, "cannot be written");
  }
  return kOk;
}

}  // namespace

void addInfoCommand(CLI::App& app, Action& action) {
  struct InfoArgs {
    std::string recording, pipeline, json;
  };
  auto a = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info",
                                     "what a recording (ROS1 bag, recording folder or KITTI sequence) holds: topics with types, counts and rates, its time span, point "
                                     "fields with the per-point time and ring they give, image sizes and encodings");
  cmd->add_option("recording", a->recording, "the recording")->required()->type_name("RECORDING.bag|FOLDER");
  cmd->add_option("--pipeline", a->pipeline, "also say what this pipeline reads from it: its topics, the cameras its calibration "
                                             "matches, the scans its trajectory file covers")
      ->type_name("PIPELINE.yaml");
  cmd->add_option("--json", a->json, "also write it all as JSON")->type_name("OUT.json");
  cmd->callback([&action, a] { action = [a] { return info(a->recording, a->pipeline, a->json); }; });
}

}  // namespace semesh::cli
