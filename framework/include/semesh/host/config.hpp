#pragma once
// The pipeline file: which plugin runs each stage, with which parameters.
//
//   name: demo
//   calibration: {camchain: camchain.yaml, lidar_imu: lidar_imu.yaml}
//   classes: ade20k                  # or a class-table file (see class_table.hpp)
//   run: {queue_depth: 64, camera_window: 0.1}
//   source:     {plugin: rosbag, path: recording.bag}
//   odometry:   {plugin: lio}
//   filters:    [{plugin: mask_erosion, kernel: 3}, {plugin: boundary_distance}]
//   map:        {voxel_size: 0.1}     # the voxel-block map every stage works on
//   integrator: {plugin: semantic_tsdf}
//   exporters:  [{plugin: ply}]
//
// `--set map.voxel_size=0.05` overrides a key (`integrator.voxel_size` is still read, as a
// deprecated name of `map.voxel_size`); list stages are addressed by plugin
// name or position (`filters.mask_erosion.kernel=5`, `filters.0.kernel=5`); every stage
// takes `enabled: false` to switch it off, and `stage.plugin=name` swaps the plugin.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "semesh/errors.hpp"
#include "semesh/export.hpp"
#include "semesh/params.hpp"
#include "semesh/stages.hpp"

namespace semesh {

struct StageConfig {
  StageKind kind = StageKind::DataSource;
  std::string path;    ///< "integrator", "filters[1]"
  std::string plugin;
  bool enabled = true;
  SourceLocation where;         ///< the stage's node
  SourceLocation plugin_where;  ///< the `plugin:` value
  std::map<std::string, ParamSource> params;
};

/// The widest run.reorder_window: events held longer would be a recording's worth of memory.
constexpr double kMaxReorderWindowS = 10.0;

struct RunSettings {
  std::size_t queue_depth = 64;      ///< events read ahead of processing
  double camera_window_s = 0.1;      ///< frames this close to a scan's time span label it
  double reorder_window_s = 0.05;    ///< events are held this long (recording time) to restore order (at most kMaxReorderWindowS)
  double log_interval_s = 5.0;       ///< seconds between log lines when not on a terminal
  /// Scan k+1's odometry and label transfer run while scan k is fused into the map (on a
  /// thread of its own); the map and mesh are the same either way.
  bool overlap_stages = true;
};

struct MapSettings {
  double voxel_size = 0.1;     ///< voxel edge [m]
  SourceLocation voxel_size_where;  ///< where it was set (file empty: the default)
};

struct PipelineConfig {
  std::string file;
  std::string name;
  std::string description;
  std::string camchain_file;   ///< resolved path, "" when none
  std::string lidar_imu_file;  ///< resolved path, "" when none
  std::string classes = "ade20k";  ///< "ade20k" or a resolved class-table file
  RunSettings run;
  MapSettings map;
  std::vector<StageConfig> stages;  ///< in pipeline order; list stages in list order
  /// The file's `vars` after overrides, relative values resolved against its folder.
  std::map<std::string, std::string> vars;

  /// Enabled stages of one kind.
  std::vector<const StageConfig*> stagesOf(StageKind kind) const;
};

/// Reads and checks the pipeline file's structure (stage keys, `plugin:` names present,
/// known top-level keys) and applies --set overrides ("stage.key=value").
/// Plugin names and parameters are checked later against the plugins' schemas.
SEMESH_API PipelineConfig loadPipelineConfig(const std::string& file,
                                             const std::vector<std::string>& overrides = {});

/// The same, with the file's relative paths resolved against `base_dir` rather than the
/// file's folder ("" = the file's): a pipeline given as a Python dict is written to a
/// temporary file, and its paths are meant from the caller's working directory.
SEMESH_API PipelineConfig loadPipelineConfigAt(const std::string& file, const std::string& base_dir,
                                               const std::vector<std::string>& overrides = {});

/// `integrator.voxel_size`, the deprecated name of `map.voxel_size`: removes it from an
/// integrator's parameters and returns its value (checked like map.voxel_size), or
/// nullopt when the parameters do not name it. Warns once per call that finds it.
SEMESH_API std::optional<double> takeDeprecatedVoxelSize(std::map<std::string, ParamSource>& params);

/// Checks a voxel size (map.voxel_size) and returns it; ConfigError naming `where` if it
/// is not a finite number in [0.005, 5] m.
SEMESH_API double checkVoxelSize(const YAML::Node& value, const SourceLocation& where, const std::string& key);

/// Kinds that take a list of stages (filters, exporters, observers).
SEMESH_API bool isListStage(StageKind kind);

}  // namespace semesh
