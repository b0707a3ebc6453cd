#include "semesh/pipeline.hpp"

#include "semesh/text_match.hpp"

namespace semesh {

namespace {

SourceLocation fileStart(const PipelineConfig& c) { return SourceLocation{c.file, 1, 1, ""}; }

/// Constructs one stage of interface type T from its config.
template <typename T>
std::unique_ptr<T> construct(const StageConfig& sc, const PluginRegistry& registry, const Calibration& calib,
                             const ClassTable& classes, const std::string& out_dir, nlohmann::json& description) {
  const PluginInfo& info = registry.require(sc.plugin, sc.kind, sc.plugin_where.file.empty() ? sc.where : sc.plugin_where);
  const ParamSet params = ParamSet::validate(info.schema, sc.params, sc.path, sc.where);
  std::unique_ptr<Stage> stage;
  try {
    stage = info.descriptor->create(StageInit{params, calib, classes, out_dir});
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError(sc.where, "stage '" + sc.path + "' (plugin '" + sc.plugin + "') could not be set up: " + e.what());
  }
  T* typed = dynamic_cast<T*>(stage.get());
  if (!typed)
    throw ConfigError(sc.where, "plugin '" + sc.plugin + "' (" + info.file + ") declares itself a " + stageName(sc.kind) +
                                    " but its object does not implement that interface");
  stage.release();
  nlohmann::json d{{"plugin", sc.plugin}, {"file", info.file}, {"params", params.asText()}};
  description[sc.path] = d;
  return std::unique_ptr<T>(typed);
}

template <typename T>
std::unique_ptr<T> single(const PipelineConfig& cfg, StageKind kind, const PluginRegistry& registry,
                          const Calibration& calib, const ClassTable& classes, const std::string& out_dir,
                          nlohmann::json& description) {
  const auto stages = cfg.stagesOf(kind);
  if (stages.empty()) return nullptr;
  return construct<T>(*stages.front(), registry, calib, classes, out_dir, description);
}

template <typename T>
std::vector<std::unique_ptr<T>> many(const PipelineConfig& cfg, StageKind kind, const PluginRegistry& registry,
                                     const Calibration& calib, const ClassTable& classes, const std::string& out_dir,
                                     nlohmann::json& description) {
  std::vector<std::unique_ptr<T>> out;
  for (const auto* sc : cfg.stagesOf(kind)) out.push_back(construct<T>(*sc, registry, calib, classes, out_dir, description));
  return out;
}

}  // namespace

Pipeline buildPipeline(const PipelineConfig& config, const PluginRegistry& registry, const std::string& out_dir) {
  Pipeline p;
  p.config = config;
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
  if (!config.stagesOf(StageKind::ProjectionFilter).empty() && config.stagesOf(StageKind::LabelTransfer).empty())
    throw ConfigError(config.stagesOf(StageKind::ProjectionFilter).front()->where,
                      "'filters' act inside the label transfer: add an enabled 'transfer' stage or disable the filters");

  p.calibration = std::make_shared<const Calibration>(loadCalibration(config.camchain_file, config.lidar_imu_file));
  p.classes = std::make_shared<const ClassTable>(ClassTable::fromSpec(config.classes));
  nlohmann::json d = nlohmann::json::object();
  p.source = single<DataSource>(config, StageKind::DataSource, registry, *p.calibration, *p.classes, out_dir, d);
  p.odometry = single<Odometry>(config, StageKind::Odometry, registry, *p.calibration, *p.classes, out_dir, d);
  p.masks = single<MaskSource>(config, StageKind::MaskSource, registry, *p.calibration, *p.classes, out_dir, d);
  p.filters = many<ProjectionFilter>(config, StageKind::ProjectionFilter, registry, *p.calibration, *p.classes, out_dir, d);
  p.transfer = single<LabelTransfer>(config, StageKind::LabelTransfer, registry, *p.calibration, *p.classes, out_dir, d);
  p.integrator = single<Integrator>(config, StageKind::Integrator, registry, *p.calibration, *p.classes, out_dir, d);
  p.uncertainty = single<Uncertainty>(config, StageKind::Uncertainty, registry, *p.calibration, *p.classes, out_dir, d);
  p.mesher = single<Mesher>(config, StageKind::Mesher, registry, *p.calibration, *p.classes, out_dir, d);
  p.exporters = many<Exporter>(config, StageKind::Exporter, registry, *p.calibration, *p.classes, out_dir, d);
  p.observers = many<Observer>(config, StageKind::Observer, registry, *p.calibration, *p.classes, out_dir, d);
  p.description = d;
  return p;
}

}  // namespace semesh
