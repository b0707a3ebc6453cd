// Time per frame of the onnx_segmenter mask source with the shipped stand-in model on a
// 640x480 simulator frame (the demo camera): the network alone and with decoding, on 1
// and 2 OpenCV threads. Run: build/bin/bench_segmenter
#include <benchmark/benchmark.h>
#include <yaml-cpp/yaml.h>

#include "semesh/host/plugin_registry.hpp"
#include "semesh/report.hpp"
#include "semesh/sim/simulator.hpp"

using namespace semesh;

namespace {

void setMemory(benchmark::State& state) { state.counters["peak_rss_MiB"] = static_cast<double>(peakRssBytes()) / (1024.0 * 1024.0); }

CameraFrame demoFrame() {
  sim::SimOptions o;  // the demo's hall (seed 1) and camera
  const sim::SimWorld world(o);
  sim::CameraOptions co;
  co.T_C_I = sim::simCameraExtrinsic(0);
  CameraFrame f;
  f.image = sim::CameraSim(co).render(world.caster, world.scene, ClassTable::ade20k(), world.trajectory, 3.0, o.epoch).image;
  return f;
}

std::unique_ptr<MaskSource> segmenter(int threads) {
  static const PluginRegistry registry(PluginRegistry::defaultSearchPath());
  static const Calibration calibration;
  static const ClassTable classes = ClassTable::ade20k();
  const PluginInfo& info = registry.require("onnx_segmenter", StageKind::MaskSource, SourceLocation{"bench", 1, 1, ""});
  std::map<std::string, ParamSource> given;
  const YAML::Node yaml = YAML::Load("{model: " SEMESH_SOURCE_DIR "/models/sim_hall_segmenter.onnx, class_ids: [0, 3, 5, 8, 38, 42, 53, 69], threads: " +
                                     std::to_string(threads) + "}");
  for (const auto& kv : yaml) given[kv.first.as<std::string>()] = ParamSource{kv.second, SourceLocation{"bench", 1, 1, ""}, ""};
  const ParamSet params = ParamSet::validate(info.schema, given, "masks", SourceLocation{"bench", 1, 1, ""});
  std::unique_ptr<Stage> stage = info.descriptor->create(StageInit{params, calibration, classes, ""});
  return std::unique_ptr<MaskSource>(dynamic_cast<MaskSource*>(stage.release()));
}

void BM_OnnxSegmenterFrame(benchmark::State& state) {
  static const CameraFrame frame = demoFrame();
  auto masks = segmenter(static_cast<int>(state.range(0)));
  RunReport report;
  masks->start(report);
  std::size_t segments = 0;
  for (auto _ : state) segments += masks->maskFor(frame)->segments.size();
  benchmark::DoNotOptimize(segments);
  state.counters["network_ms"] = 1000.0 * report.stageTime("masks.model_inference") / static_cast<double>(state.iterations());
  state.counters["decoding_ms"] = 1000.0 * report.stageTime("masks.model_decoding") / static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
  setMemory(state);
}
BENCHMARK(BM_OnnxSegmenterFrame)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
