#pragma once
// Building a pipeline from its configuration, and running it.
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "semesh/calibration.hpp"
#include "semesh/host/config.hpp"
#include "semesh/export.hpp"
#include "semesh/host/plugin_registry.hpp"
#include "semesh/report.hpp"
#include "semesh/stages.hpp"

namespace semesh {

/// Every stage of a pipeline, constructed and checked.
struct Pipeline {
  PipelineConfig config;
  // Held on the heap: stages keep references to them (StageInit), which must stay valid
  // when the Pipeline object itself is moved.
  std::shared_ptr<const Calibration> calibration;
  std::shared_ptr<const ClassTable> classes;
  std::unique_ptr<DataSource> source;
  std::unique_ptr<Odometry> odometry;
  std::unique_ptr<MaskSource> masks;
  std::vector<std::unique_ptr<ProjectionFilter>> filters;
  std::unique_ptr<LabelTransfer> transfer;
  std::unique_ptr<Integrator> integrator;
  std::unique_ptr<Uncertainty> uncertainty;
  std::unique_ptr<Mesher> mesher;
  std::vector<std::unique_ptr<Exporter>> exporters;
  std::vector<std::unique_ptr<Observer>> observers;
  /// "integrator" -> "semantic_tsdf", and each stage's final parameters, for the report.
  nlohmann::json description;
};

/// Resolves plugins, validates every stage's parameters against its schema, loads the
/// calibration and constructs the stages. Throws ConfigError (file, line, key) on problems.
SEMESH_API Pipeline buildPipeline(const PipelineConfig& config, const PluginRegistry& registry,
                                  const std::string& out_dir);

/// What buildPipeline checks before it opens anything: the stages a run needs and their
/// dependencies, every plugin and parameter, the class table; not the calibration, the
/// recording or any file a stage reads (`semesh validate --skip-inputs`). Returns each
/// enabled stage's plugin and parameters, as Pipeline::description.
SEMESH_API nlohmann::json checkPipelineConfig(const PipelineConfig& config, const PluginRegistry& registry);

/// Only the stages of the given kinds (e.g. the mesher and exporters for `semesh remesh`),
/// with the class table and calibration; no data source or odometry is required.
SEMESH_API Pipeline buildStages(const PipelineConfig& config, const PluginRegistry& registry, const std::string& out_dir,
                                const std::vector<StageKind>& kinds);

struct RunOptions {
  std::string out_dir;
  bool progress_on_terminal = true;  ///< draw a progress bar when stderr is a terminal
  /// Checked after every scan; when it becomes true the run stops and exports what it has.
  const std::atomic<bool>* interrupt = nullptr;
  /// A map file to continue from (its voxel size must be the integrator's).
  std::string load_map;
  /// Where to save the map at the end of the run, whatever ended it (also Ctrl-C, a bad
  /// recording, the memory budget); "" = not saved.
  std::string save_map;
  /// Also save it every N scans (0 = only at the end).
  std::size_t save_map_every = 0;
};

struct RunResult {
  bool interrupted = false;
  std::size_t scans_processed = 0;
  double wall_seconds = 0.0;
  double recording_seconds = 0.0;
  RunReport report;
};

/// Runs a built pipeline to the end of its recording (or until interrupted), then the
/// exporters; writes OUT/report.json and OUT/trajectory.tum.
SEMESH_API void runPipeline(Pipeline& pipeline, const RunOptions& options, RunResult& result);

/// Human summary: the files written into `out_dir` (none listed when empty), the scans
/// integrated and skipped with why, the real-time factor and peak memory; with `verbose`
/// also the time per stage and per scan and every counter.
SEMESH_API std::string formatSummary(const RunResult& result, const std::string& out_dir = "", bool verbose = false);

}  // namespace semesh
