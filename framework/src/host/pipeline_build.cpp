#include "semesh/host/pipeline.hpp"

#include <algorithm>

#include "semesh/util/text_match.hpp"

namespace semesh {

namespace {

SourceLocation fileStart(const PipelineConfig& c) { return SourceLocation{c.file, 1, 1, ""}; }

/// A stage whose plugin is resolved and whose parameters are validated, not yet built.
struct ResolvedStage {
  const StageConfig* config;
  const PluginInfo* plugin;
  ParamSet params;
};

ResolvedStage resolve(const StageConfig& sc, const PluginRegistry& registry) {
  const PluginInfo& info = registry.require(sc.plugin, sc.kind, sc.plugin_where.file.empty() ? sc.where : sc.plugin_where);
  return ResolvedStage{&sc, &info, ParamSet::validate(info.schema, sc.params, sc.path, sc.where)};
}

/// Constructs one stage of interface type T.
template <typename T>
std::unique_ptr<T> construct(const ResolvedStage& r, const Calibration& calib, const ClassTable& classes,
                             const std::string& out_dir, double voxel_size, nlohmann::json& description) {
  const StageConfig& sc = *r.config;
  std::unique_ptr<Stage> stage;
  try {
    stage = r.plugin->descriptor->create(StageInit{r.params, calib, classes, out_dir, voxel_size});
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError(sc.where, "stage '" + sc.path + "' (plugin '" + sc.plugin + "') could not be set up: " + e.what());
  }
  T* typed = dynamic_cast<T*>(stage.get());
  if (!typed)
    throw ConfigError(sc.where, "plugin '" + sc.plugin + "' (" + r.plugin->file + ") declares itself a " + stageName(sc.kind) +
                                    " but its object does not implement that interface");
  stage.release();
  description[sc.path] = nlohmann::json{{"plugin", sc.plugin}, {"file", r.plugin->file}, {"params", r.params.asText()}};
  return std::unique_ptr<T>(typed);
}

/// Stages that were each set up fine but cannot work together on this recording: said
/// before the run, where it used to end with "scans processed 0".
void refuseWhatCannotWork(const Pipeline& p, const PipelineConfig& config) {
  const DataSource::Streams streams = p.source->streams();
  auto where = [&](StageKind kind) { return config.stagesOf(kind).front()->where; };
  const std::string odometry = config.stagesOf(StageKind::Odometry).front()->plugin;
  if (p.odometry->needsImu() && streams.imu == false)
    throw ConfigError(where(StageKind::Odometry), "odometry '" + odometry +
                                                      "' needs IMU data, and the source reads none: give the source its IMU "
                                                      "(source.topics.imu, or imu_file), take poses from the LiDAR alone "
                                                      "(odometry: {plugin: lidar_odometry}), or from a file made elsewhere "
                                                      "(odometry: {plugin: trajectory_file, path: poses.tum})");
  if (p.transfer && p.transfer->needsCameras() && streams.cameras == std::size_t{0})
    throw ConfigError(where(StageKind::LabelTransfer), "transfer '" + config.stagesOf(StageKind::LabelTransfer).front()->plugin +
                                                           "' labels points from camera frames, and the source reads none: give it "
                                                           "camera topics (source.topics.cameras) or disable the transfer and the masks");
}

/// The stages a run needs and the ones that need each other, from the file alone.
void checkStructure(const PipelineConfig& config) {
  auto need = [&](StageKind kind, const std::string& why) {
    if (config.stagesOf(kind).empty())
      throw ConfigError(fileStart(config), std::string("the pipeline has no enabled '") + stageKey(kind) + "' stage (" + why + ")");
  };
  need(StageKind::DataSource, "where the recording comes from");
  need(StageKind::Odometry, "the poses every other stage needs");
  for (StageKind dependent : {StageKind::Mesher, StageKind::Uncertainty})
    if (!config.stagesOf(dependent).empty() && config.stagesOf(StageKind::Integrator).empty())
      throw ConfigError(config.stagesOf(dependent).front()->where,
                        std::string("'") + stageKey(dependent) + "' needs an enabled 'integrator' stage to read the map from");
  // Masks nothing reads would be decoded for every frame and then dropped, and the run
  // would make an unlabelled map without a word.
  if (!config.stagesOf(StageKind::MaskSource).empty() && config.stagesOf(StageKind::LabelTransfer).empty())
    throw ConfigError(config.stagesOf(StageKind::MaskSource).front()->where,
                      "'masks' are read but no 'transfer' stage labels the points with them: add one (transfer: {plugin: direct_projection}) "
                      "or disable the masks");
  if (!config.stagesOf(StageKind::ProjectionFilter).empty() && config.stagesOf(StageKind::LabelTransfer).empty())
    throw ConfigError(config.stagesOf(StageKind::ProjectionFilter).front()->where,
                      "'filters' act inside the label transfer: add an enabled 'transfer' stage or disable the filters");
}

}  // namespace

nlohmann::json checkPipelineConfig(const PipelineConfig& config, const PluginRegistry& registry) {
  checkStructure(config);
  nlohmann::json d = nlohmann::json::object();
  for (const auto& sc : config.stages)
    if (sc.enabled) {
      const ResolvedStage r = resolve(sc, registry);
      d[sc.path] = nlohmann::json{{"plugin", sc.plugin}, {"file", r.plugin->file}, {"params", r.params.asText()}};
    }
  ClassTable::fromSpec(config.classes);  // a table file is configuration, not an input
  return d;
}

/// Whether a stage of `p` reads camera pixels; the source skips decoding them when none does.
bool readsImagePixels(const Pipeline& p) {
  if (p.masks && p.masks->readsImagePixels()) return true;
  if (p.transfer && p.transfer->readsImagePixels()) return true;
  for (const auto& o : p.observers)
    if (o->readsImagePixels()) return true;
  return false;
}

Pipeline buildPipeline(const PipelineConfig& config, const PluginRegistry& registry, const std::string& out_dir) {
  checkStructure(config);
  Pipeline p = buildStages(config, registry, out_dir, allStageKinds());
  refuseWhatCannotWork(p, config);
  p.source->setImagePixelsNeeded(readsImagePixels(p));
  return p;
}

Pipeline buildStages(const PipelineConfig& config, const PluginRegistry& registry, const std::string& out_dir,
                     const std::vector<StageKind>& kinds) {
  Pipeline p;
  p.config = config;
  // Every plugin and parameter first (a typo is reported before a missing file), then the
  // calibration and class table, then the stages in pipeline order.
  std::vector<ResolvedStage> resolved;
  for (const auto& sc : config.stages)
    if (sc.enabled && std::find(kinds.begin(), kinds.end(), sc.kind) != kinds.end()) resolved.push_back(resolve(sc, registry));
  p.calibration = std::make_shared<const Calibration>(loadCalibration(config.camchain_file, config.lidar_imu_file));
  p.classes = std::make_shared<const ClassTable>(ClassTable::fromSpec(config.classes));
  nlohmann::json d = nlohmann::json::object();
  auto one = [&](StageKind kind, auto& slot) {
    using T = typename std::decay_t<decltype(slot)>::element_type;
    for (const auto& r : resolved)
      if (r.config->kind == kind) slot = construct<T>(r, *p.calibration, *p.classes, out_dir, config.map.voxel_size, d);
  };
  auto list = [&](StageKind kind, auto& slots) {
    using T = typename std::decay_t<decltype(slots)>::value_type::element_type;
    for (const auto& r : resolved)
      if (r.config->kind == kind) slots.push_back(construct<T>(r, *p.calibration, *p.classes, out_dir, config.map.voxel_size, d));
  };
  one(StageKind::DataSource, p.source);
  one(StageKind::Odometry, p.odometry);
  one(StageKind::MaskSource, p.masks);
  list(StageKind::ProjectionFilter, p.filters);
  one(StageKind::LabelTransfer, p.transfer);
  one(StageKind::Integrator, p.integrator);
  one(StageKind::Uncertainty, p.uncertainty);
  one(StageKind::Mesher, p.mesher);
  list(StageKind::Exporter, p.exporters);
  list(StageKind::Observer, p.observers);
  p.description = d;
  return p;
}

}  // namespace semesh
