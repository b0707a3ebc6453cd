#include "fuzz_targets.hpp"

#include <unistd.h>

#include <cstring>
#include <fstream>

#include <boost/filesystem.hpp>
#include <opencv2/core.hpp>

#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/calibration.hpp"
#include "semesh/host/config.hpp"
#include "semesh/errors.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/host/plugin_registry.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/stages.hpp"

namespace semesh::fuzz {

namespace {

namespace fs = boost::filesystem;

/// A private scratch folder per process (file-based parsers get the bytes as a file).
const std::string& scratch() {
  static const std::string dir = [] {
    const fs::path p = fs::temp_directory_path() / ("semesh-fuzz-" + std::to_string(getpid()));
    fs::create_directories(p);
    return p.string();
  }();
  return dir;
}

std::string writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `body`; a semesh::Error is the right answer to bad input.
template <typename F>
void acceptErrors(F&& body) {
  try {
    body();
  } catch (const Error&) {
  }
}

void pipelineYaml(const std::uint8_t* d, std::size_t n) {
  const std::string path = writeScratch("pipeline.yaml", d, n);
  acceptErrors([&] { loadPipelineConfig(path, {"integrator.voxel_size=0.2"}); });
}

void calibration(const std::uint8_t* d, std::size_t n) {
  if (n == 0) return;
  // The first byte picks the file kind: even = a Kalibr camchain, odd = a LiDAR-IMU extrinsic.
  const std::string path = writeScratch("calib.yaml", d + 1, n - 1);
  acceptErrors([&] {
    if (d[0] % 2 == 0) loadCalibration(path, "");
    else loadCalibration("", path);
  });
}

/// Little-endian reads from the fuzz input; false when it runs out.
struct Reader {
  const std::uint8_t* d;
  std::size_t n, at = 0;
  template <typename T>
  bool get(T& v) {
    if (n - at < sizeof(T)) return false;
    std::memcpy(&v, d + at, sizeof(T));
    at += sizeof(T);
    return true;
  }
};

void pointCloud2(const std::uint8_t* d, std::size_t n) {
  Reader r{d, n};
  std::uint16_t height = 0, width = 0, step = 0;
  std::uint8_t flags = 0, nfields = 0;
  if (!r.get(height) || !r.get(width) || !r.get(step) || !r.get(flags) || !r.get(nfields)) return;
  PointCloud2View v;
  v.topic = "/fuzz/points";
  v.height = height;
  v.width = width;
  v.point_step = step;
  v.row_step = static_cast<std::uint32_t>(step) * width;
  v.is_bigendian = flags & 1;
  for (int f = 0; f < nfields; ++f) {
    std::uint8_t len = 0;
    if (!r.get(len) || n - r.at < len) return;
    FieldDesc fd;
    fd.name.assign(reinterpret_cast<const char*>(d + r.at), len);
    r.at += len;
    std::uint16_t offset = 0;
    std::uint8_t type = 0, count = 0;
    if (!r.get(offset) || !r.get(type) || !r.get(count)) return;
    fd.offset = offset;
    fd.datatype = type;
    fd.count = count;
    v.fields.push_back(fd);
  }
  v.data = d + r.at;
  v.size = n - r.at;
  DecodeOptions o;
  o.fallback = (flags & 2) ? PointTime::None : PointTime::Azimuth;
  if (flags & 4) o.time_field = "time_sec+time_nsec";
  DecodeStats stats;
  acceptErrors([&] { decodePointCloud2(v, o, stats); });
}

void cocoPanoptic(const std::uint8_t* d, std::size_t n) {
  Reader r{d, n};
  std::uint32_t json_len = 0;
  if (!r.get(json_len) || json_len > n - r.at) return;
  const fs::path folder = fs::path(scratch()) / "masks";
  fs::create_directories(folder);
  writeScratch("masks/1000000000.json", d + r.at, json_len);
  writeScratch("masks/1000000000.png", d + r.at + json_len, n - r.at - json_len);
  static const PluginRegistry registry;
  static const Calibration calib;
  static const ClassTable classes = ClassTable::ade20k();
  acceptErrors([&] {
    const PluginInfo& info = registry.require("coco_panoptic", StageKind::MaskSource, SourceLocation{"fuzz", 1, 1, ""});
    std::map<std::string, ParamSource> given;
    given["path"] = ParamSource{YAML::Node(folder.string()), SourceLocation{"fuzz", 1, 1, ""}, ""};
    const ParamSet params = ParamSet::validate(info.schema, given, "masks", SourceLocation{"fuzz", 1, 1, ""});
    std::unique_ptr<Stage> stage = info.descriptor->create(StageInit{params, calib, classes, ""});
    auto* masks = dynamic_cast<MaskSource*>(stage.get());
    if (!masks) return;
    RunReport report;
    masks->start(report);
    CameraFrame frame;
    frame.stamp = 1000000000;
    frame.image = cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 0));
    masks->maskFor(frame);
  });
}

void ply(const std::uint8_t* d, std::size_t n) {
  const std::string path = writeScratch("mesh.ply", d, n);
  acceptErrors([&] { readPly(path); });
  acceptErrors([&] { readSemanticMeshPly(path); });
  acceptErrors([&] { eval::loadGroundTruth(path, 1000, 1); });
}

void pcd(const std::uint8_t* d, std::size_t n) {
  const std::string path = writeScratch("cloud.pcd", d, n);
  acceptErrors([&] { eval::loadGroundTruth(path, 1000, 1); });
}

void map(const std::uint8_t* d, std::size_t n) {
  const std::string bytes(reinterpret_cast<const char*>(d), n);
  acceptErrors([&] { parseMap(bytes, "fuzz.smap"); });
}

}  // namespace

const std::vector<FuzzTarget>& fuzzTargets() {
  static const std::vector<FuzzTarget> targets{{"pipeline_yaml", pipelineYaml}, {"calibration", calibration}, {"pointcloud2", pointCloud2},
                                               {"coco_panoptic", cocoPanoptic}, {"ply", ply},                 {"pcd", pcd},
                                               {"map", map}};
  return targets;
}

const FuzzTarget* findTarget(const std::string& name) {
  for (const FuzzTarget& t : fuzzTargets())
    if (name == t.name) return &t;
  return nullptr;
}

std::string encodePointCloud2(const PointCloud2View& v) {
  std::string out;
  auto put = [&](auto x) { out.append(reinterpret_cast<const char*>(&x), sizeof(x)); };
  put(static_cast<std::uint16_t>(v.height));
  put(static_cast<std::uint16_t>(v.width));
  put(static_cast<std::uint16_t>(v.point_step));
  put(static_cast<std::uint8_t>(v.is_bigendian ? 1 : 0));
  put(static_cast<std::uint8_t>(v.fields.size()));
  for (const FieldDesc& f : v.fields) {
    put(static_cast<std::uint8_t>(f.name.size()));
    out += f.name;
    put(static_cast<std::uint16_t>(f.offset));
    put(static_cast<std::uint8_t>(f.datatype));
    put(static_cast<std::uint8_t>(f.count));
  }
  out.append(reinterpret_cast<const char*>(v.data), v.size);
  return out;
}

std::string encodeMaskPair(const std::string& json, const std::string& png) {
  std::string out;
  const auto n = static_cast<std::uint32_t>(json.size());
  out.append(reinterpret_cast<const char*>(&n), 4);
  return out + json + png;
}

}  // namespace semesh::fuzz
