#include "py_map.hpp"

#include <fstream>

#include <boost/filesystem.hpp>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "semesh/errors.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/point_types.hpp"

namespace fs = boost::filesystem;

namespace semesh::py {

namespace {

/// The configuration of a pipeline file holding just `stages` (a JSON object: JSON is
/// YAML), its relative paths resolved against the working directory.
PipelineConfig configFromJson(const nlohmann::json& stages) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("semesh-map-%%%%-%%%%");
  fs::create_directories(dir);
  const std::string file = (dir / "map_stages.yaml").string();
  std::ofstream(file) << stages.dump(2) << "\n";
  try {
    PipelineConfig cfg = loadPipelineConfigAt(file, fs::current_path().string());
    fs::remove_all(dir);
    return cfg;
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
}

nlohmann::json withPlugin(const pyb::object& given, const char* plugin, const char* where) {
  nlohmann::json stage = given.is_none() ? nlohmann::json::object() : fromPython(given);
  if (!stage.is_object()) throw ConfigError(SourceLocation{where, -1, -1, ""}, "stage parameters must be a dict");
  if (!stage.contains("plugin")) stage["plugin"] = plugin;
  return stage;
}

PipelineConfig integratorConfig(double voxel_size, const pyb::object& integrator, const std::string& classes) {
  return configFromJson({{"classes", classes}, {"map", {{"voxel_size", voxel_size}}}, {"integrator", withPlugin(integrator, "semantic_tsdf", "semesh.Map")}});
}

Eigen::Isometry3d checkedPose(const Eigen::Matrix4d& pose) {
  if (!pose.allFinite()) throw DataError("pose", "has non-finite entries");
  if ((pose.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) throw DataError("pose", "must be a rigid 4x4 transform (last row 0 0 0 1)");
  const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (off > 1e-6 || R.determinant() < 0)
    throw DataError("pose", "has a rotation that is not orthonormal (|R^T R - I| = " + std::to_string(off) + ", det " + std::to_string(R.determinant()) + ")");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = pose;
  return T;
}

template <typename T>
std::optional<Column<T>> optionalColumn(const pyb::object& o, std::size_t n, const char* name) {
  if (o.is_none()) return std::nullopt;
  auto a = Column<T>::ensure(o);
  if (!a || a.ndim() != 1 || a.shape(0) != static_cast<pyb::ssize_t>(n))
    throw pyb::value_error(std::string(name) + " must be a one-dimensional array of one entry per point (" + std::to_string(n) + ")");
  return a;
}

}  // namespace

Map::Map(double voxel_size, const PipelineConfig& cfg) : map_(voxel_size), classes_(cfg.classes) {
  stages_ = buildStages(cfg, registry(), "", {StageKind::Integrator});
  if (!stages_.integrator) throw ConfigError(SourceLocation{cfg.file, -1, -1, ""}, "has no integrator stage");
  stages_.integrator->start(report_);
}

Map::Map(double voxel_size, const pyb::object& integrator, const std::string& classes)
    : Map(voxel_size, integratorConfig(voxel_size, integrator, classes)) {}

void Map::adopt(SemanticMap&& loaded, std::size_t scans) {
  map_ = std::move(loaded);
  scans_ = scans;
  stages_.integrator->mapLoaded(map_);
}

std::unique_ptr<Map> Map::load(const std::string& path, const pyb::object& integrator) {
  MapFileInfo info;
  SemanticMap loaded = loadMap(path, &info);
  auto m = std::make_unique<Map>(info.voxel_size, integrator, info.classes);
  m->adopt(std::move(loaded), info.scans);
  return m;
}

std::unique_ptr<Map> Map::loadForRun(const std::string& path, const PipelineConfig& cfg) {
  MapFileInfo info;
  SemanticMap loaded = loadMap(path, &info);
  std::unique_ptr<Map> m(new Map(info.voxel_size, cfg));
  m->adopt(std::move(loaded), info.scans);
  return m;
}

void Map::integrate(const Column<float>& points, const Eigen::Matrix4d& pose, const pyb::object& labels, const pyb::object& instances,
                    const pyb::object& scores) {
  if (points.ndim() != 2 || points.shape(1) != 3) throw pyb::value_error("points must be an N x 3 array (x, y, z in the sensor frame)");
  const std::size_t n = points.shape(0);
  const Eigen::Isometry3d T_W_L = checkedPose(pose);
  const auto label = optionalColumn<std::uint16_t>(labels, n, "labels");
  const auto instance = optionalColumn<std::uint32_t>(instances, n, "instances");
  const auto score = optionalColumn<float>(scores, n, "scores");
  // The fields the pipeline's label transfer fills; without labels, what it hands on for a
  // geometry-only scan (no class, no confidence, seen by no camera).
  LabelledCloud& cloud = cloud_;
  cloud.resize(n);
  const float* xyz = points.data();
  for (std::size_t i = 0; i < n; ++i) {
    LabelledPoint& q = cloud[i];
    q.x = xyz[3 * i];
    q.y = xyz[3 * i + 1];
    q.z = xyz[3 * i + 2];
    q.data[3] = 1.0f;
    q.intensity = 0.0f;
    q.t_ns = 0;
    q.ring = 0;
    q.label = label ? label->data()[i] : kNoLabel;
    q.instance = instance ? instance->data()[i] : 0;
    q.confidence = score ? score->data()[i] : (label && q.label != kNoLabel ? 1.0f : 0.0f);
    q.index = static_cast<std::uint32_t>(i);
    q.views = label ? 1 : 0;
  }
  pyb::gil_scoped_release unlocked;  // other Python threads run while the scan is fused
  BlockIndexSet changed;
  const auto t0 = std::chrono::steady_clock::now();
  stages_.integrator->integrate(cloud, T_W_L, map_, changed);
  integrator_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++scans_;
  unsettled_ = true;
}

pyb::dict Map::extractMesh(const pyb::kwargs& mesher_params) {
  // The integrator settles what it keeps for the end of the input (as after a run's last
  // scan; once, not again until more scans came), then the mesher meshes every block. A
  // loaded map is settled: it meshes as `semesh remesh` does.
  const PipelineConfig cfg = configFromJson(
      {{"classes", classes_}, {"map", {{"voxel_size", map_.voxelSize()}}}, {"mesher", withPlugin(mesher_params, "marching_cubes", "semesh.Map.extract_mesh")}});
  Pipeline p = buildStages(cfg, registry(), "", {StageKind::Mesher});
  if (!p.mesher) throw ConfigError(SourceLocation{"semesh.Map.extract_mesh", -1, -1, ""}, "no mesher was built");
  SemanticMesh mesh;
  {
    pyb::gil_scoped_release unlocked;
    if (unsettled_) {
      BlockIndexSet settled;
      stages_.integrator->flush(map_, settled);
      unsettled_ = false;
    }
    RunReport report;
    p.mesher->start(report);
    BlockIndexSet all;
    for (const BlockIndex& b : map_.blockIndices()) all.insert(b);
    p.mesher->update(map_, all);
    p.mesher->finish();
    mesh = p.mesher->mesh();
  }
  return meshArrays(std::move(mesh));
}

void Map::save(const std::string& path) const {
  MapFileInfo info;
  info.voxel_size = map_.voxelSize();
  info.blocks = map_.blockCount();
  info.scans = scans_;
  info.classes = classes_;
  info.written_by = std::string("semesh ") + SEMESH_VERSION_STRING;
  pyb::gil_scoped_release unlocked;
  saveMap(map_, info, path);
}

pyb::object Map::counters() const { return toPython(report_.toJson().value("counters", nlohmann::json::object())); }

void addMap(pyb::module_& m) {
  pyb::class_<Map>(m, "Map", "The label-aware TSDF map: integrate scans from NumPy, extract the mesh, save and load .smap files.")
      .def(pyb::init<double, const pyb::object&, const std::string&>(), pyb::arg("voxel_size") = 0.1, pyb::arg("integrator") = pyb::none(),
           pyb::arg("classes") = "ade20k",
           "voxel_size [m]; integrator: the integrator stage's parameters as in a pipeline file (plugin: semantic_tsdf by "
           "default); classes: 'ade20k' or a class-table file")
      .def_static("_load", &Map::load, pyb::arg("path"), pyb::arg("integrator") = pyb::none())
      .def("integrate", &Map::integrate, pyb::arg("points"), pyb::arg("pose"), pyb::arg("labels") = pyb::none(), pyb::arg("instances") = pyb::none(),
           pyb::arg("scores") = pyb::none(),
           "fuse one scan: points N x 3 in the sensor frame, pose 4 x 4 world-from-sensor; optional per-point class ids "
           "(65535 = none), instance ids and label confidences in [0, 1] (1 where labels are given without scores)")
      .def("_extract_mesh", &Map::extractMesh)
      .def("_save", &Map::save, pyb::arg("path"))
      .def_property_readonly("voxel_size", &Map::voxelSize)
      .def_property_readonly("blocks", &Map::blocks)
      .def_property_readonly("bytes", &Map::bytes)
      .def_property_readonly("scans", &Map::scans)
      .def_property_readonly("counters", &Map::counters)
      .def_property_readonly("integrator_seconds", &Map::integratorSeconds,
                             "seconds spent in the integrator itself over all scans (integrate's time without the conversion from NumPy)");
}

}  // namespace semesh::py
