#pragma once
// semesh.Map: the label-aware TSDF as a Python object, fed from NumPy arrays (points in the
// sensor frame, a 4x4 pose), meshed on request, saved and loaded as the command line's
// .smap files. Its stages are the pipeline's own plugins.
#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "bindings.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/pipeline.hpp"
#include "semesh/point_types.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::py {

template <typename T>
using Column = pyb::array_t<T, pyb::array::c_style | pyb::array::forcecast>;

class Map {
 public:
  /// A new map; `integrator` the stage's parameters as in a pipeline file (a dict, or None
  /// for semantic_tsdf's defaults), `classes` "ade20k" or a class-table file.
  Map(double voxel_size, const pyb::object& integrator, const std::string& classes);
  /// A map file, fused into further by `integrator` (None: semantic_tsdf's defaults).
  static std::unique_ptr<Map> load(const std::string& path, const pyb::object& integrator);
  /// A map a run saved, fused into further by that run's own integrator (its pipeline `cfg`).
  static std::unique_ptr<Map> loadForRun(const std::string& path, const PipelineConfig& cfg);

  void integrate(const Column<float>& points, const Eigen::Matrix4d& pose, const pyb::object& labels, const pyb::object& instances,
                 const pyb::object& scores);
  pyb::dict extractMesh(const pyb::kwargs& mesher_params);
  void save(const std::string& path) const;

  double voxelSize() const { return map_.voxelSize(); }
  std::size_t blocks() const { return map_.blockCount(); }
  std::size_t bytes() const { return map_.blockCount() * map_.bytesPerBlock(); }
  std::size_t scans() const { return scans_; }
  /// Seconds spent inside the integrator's own integrate(), over all scans: what the same
  /// scans cost in C++, without the conversion from NumPy (for bench/python_integrate.py).
  double integratorSeconds() const { return integrator_s_; }
  pyb::object counters() const;

 private:
  Map(double voxel_size, const PipelineConfig& cfg);
  void adopt(SemanticMap&& loaded, std::size_t scans);

  SemanticMap map_;
  std::string classes_;
  Pipeline stages_;  ///< the integrator
  RunReport report_;
  std::size_t scans_ = 0;
  bool unsettled_ = false;  ///< scans came since the integrator last settled the map
  double integrator_s_ = 0;
  LabelledCloud cloud_;  ///< the scan being fused; kept, so that its memory is reused scan after scan
};

}  // namespace semesh::py
