// One test per kind of configuration error: each message must name the file, the line
// and the key, as a user needs to fix it.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include "semesh/host/pipeline.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

const PluginRegistry& registry() {
  static const PluginRegistry r({SEMESH_TEST_PLUGIN_DIR});
  return r;
}

/// Loads and builds a pipeline from `yaml`; returns the error text ("" when it is valid).
std::string buildError(const std::string& yaml, const std::vector<std::string>& overrides = {},
                       std::string* file_out = nullptr) {
  static TempDir dir;
  static int n = 0;
  const std::string file = dir.file("pipeline" + std::to_string(n++) + ".yaml");
  writeFile(file, yaml);
  if (file_out) *file_out = file;
  try {
    const PipelineConfig cfg = loadPipelineConfig(file, overrides);
    buildPipeline(cfg, registry(), "");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kValid =
    "name: t\n"
    "source: {plugin: test_source, scans: 3}\n"
    "odometry: {plugin: test_odometry}\n";

void expectHas(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "expected '" << part << "' in:\n" << text;
}

}  // namespace

TEST(ConfigErrors, ValidPipelineBuilds) { EXPECT_EQ(buildError(kValid), ""); }

TEST(ConfigErrors, UnknownPluginListsClosestAndAvailable) {
  std::string file;
  const std::string e = buildError("source: {plugin: test_source}\nodometry:\n  plugin: test_odometr\n", {}, &file);
  expectHas(e, file + ":3:11: error: unknown plugin 'test_odometr'");
  expectHas(e, "did you mean 'test_odometry'");
  expectHas(e, "available odometry plugins: test_odometry");
}

TEST(ConfigErrors, UnknownKeySuggestsTheRightOne) {
  std::string file;
  const std::string e = buildError("odometry: {plugin: test_odometry}\nsource:\n  plugin: test_source\n  scanz: 3\n", {}, &file);
  expectHas(e, file + ":4:10: error: unknown key 'source.scanz'");
  expectHas(e, "did you mean 'scans'");
}

TEST(ConfigErrors, MissingRequiredKey) {
  std::string file;
  const std::string e = buildError(kValid + "observers:\n  - plugin: test_observer\n", {}, &file);
  expectHas(e, file + ":5:5: error: missing required key 'observers[0].file'");
}

TEST(ConfigErrors, WrongType) {
  std::string file;
  const std::string e = buildError("source:\n  plugin: test_source\n  scans: many\nodometry: {plugin: test_odometry}\n", {}, &file);
  expectHas(e, file + ":3:10: error: 'source.scans': wrong type: expected int, got 'many'");
}

TEST(ConfigErrors, ValueOutOfRange) {
  std::string file;
  const std::string e = buildError("source:\n  plugin: test_source\n  scans: -4\nodometry: {plugin: test_odometry}\n", {}, &file);
  expectHas(e, file + ":3:10: error: 'source.scans': value -4 is out of range [0, 100000]");
}

TEST(ConfigErrors, ValueNotAmongChoices) {
  const std::string e = buildError("source: {plugin: test_source, mode: plain}\nodometry: {plugin: test_odometry}\n");
  expectHas(e, "'source.mode': value 'plain' is not one of plane, box (did you mean 'plane'?)");
}

TEST(ConfigErrors, AbiMismatch) {
  std::string file;
  const std::string e = buildError(kValid + "observers: [{plugin: test_wrong_abi}]\n", {}, &file);
  expectHas(e, file + ":4:22: error: plugin 'test_wrong_abi'");
  expectHas(e, "ABI mismatch, built for plugin ABI 0, this semesh has ABI " + std::to_string(kPluginAbiVersion));
}

TEST(ConfigErrors, PluginOfTheWrongStageKind) {
  std::string file;
  const std::string e = buildError(kValid + "integrator:\n  plugin: test_source\n", {}, &file);
  expectHas(e, file + ":5:11: error: plugin 'test_source' is a data source plugin, but this stage needs a integrator plugin");
  expectHas(e, "belongs under 'source'");
}

TEST(ConfigErrors, PluginWhoseObjectIsNotWhatItDeclares) {
  const std::string e = buildError(kValid + "integrator: {plugin: test_liar}\n");
  expectHas(e, "declares itself a integrator but its object does not implement that interface");
}

TEST(ConfigErrors, MalformedYamlNamesThePosition) {
  std::string file;
  const std::string e = buildError("source: {plugin: test_source\nodometry: [\n", {}, &file);
  expectHas(e, file + ":");
  expectHas(e, "malformed YAML");
}

TEST(ConfigErrors, UnknownTopLevelKey) {
  std::string file;
  const std::string e = buildError(kValid + "integrater: {plugin: x}\n", {}, &file);
  expectHas(e, file + ":4:1: error: unknown top-level key 'integrater' (did you mean 'integrator'?)");
}

TEST(ConfigErrors, MissingStagesAndPluginKey) {
  expectHas(buildError("odometry: {plugin: test_odometry}\n"), "the pipeline has no enabled 'source' stage");
  std::string file;
  const std::string e = buildError("source: {scans: 3}\nodometry: {plugin: test_odometry}\n", {}, &file);
  expectHas(e, file + ":1:9: error: missing required key 'source.plugin'");
  expectHas(buildError(kValid + "mesher: {plugin: x}\n"), "'mesher' needs an enabled 'integrator' stage");
  // Masks that no transfer reads: refused where they are given, naming the stage to add.
  const std::string masks = buildError(kValid + "masks: {plugin: x}\n", {}, &file);
  expectHas(masks, file + ":4:");
  expectHas(masks, "no 'transfer' stage labels the points with them");
  expectHas(masks, "transfer: {plugin: direct_projection}");
}

TEST(ConfigErrors, AnInertialOdometryWithoutImuDataIsRefusedBeforeTheRun) {
  std::string file;
  const std::string base = "name: t\nsource: {plugin: test_source, scans: 3, says_imu: ";
  const std::string e = buildError(base + "0}\nodometry: {plugin: test_odometry, needs_imu: true}\n", {}, &file);
  expectHas(e, file + ":3:");
  expectHas(e, "odometry 'test_odometry' needs IMU data, and the source reads none");
  expectHas(e, "trajectory_file");
  // With IMU data, or a source that does not say: built.
  EXPECT_EQ(buildError(base + "1}\nodometry: {plugin: test_odometry, needs_imu: true}\n"), "");
  EXPECT_EQ(buildError(base + "-1}\nodometry: {plugin: test_odometry, needs_imu: true}\n"), "");
  EXPECT_EQ(buildError(base + "0}\nodometry: {plugin: test_odometry}\n"), "");
}

TEST(ConfigErrors, AListEntryIsAddedWithPlusEquals) {
  // A viewer (here the test observer) added to a pipeline that has none, and an exporter
  // with a parameter: built, as entries at the end of their lists.
  EXPECT_EQ(buildError(kValid, {"observers+={plugin: test_observer, file: seen.txt}", "exporters+=test_exporter"}), "");
  TempDir d;
  writeFile(d.file("p.yaml"), kValid + "exporters: [{plugin: test_exporter}]\n");
  const PipelineConfig cfg = loadPipelineConfig(d.file("p.yaml"), {"exporters+={plugin: test_exporter, enabled: false}", "observers+=test_observer"});
  std::vector<const StageConfig*> exporters;
  for (const auto& s : cfg.stages)
    if (s.kind == StageKind::Exporter) exporters.push_back(&s);
  ASSERT_EQ(exporters.size(), 2u);
  EXPECT_EQ(exporters[1]->path, "exporters[1]");
  EXPECT_FALSE(exporters[1]->enabled);
  // And addressed by position afterwards, as entries from the file are: the observer's
  // required key given after it was added.
  expectHas(buildError(kValid, {"observers+=test_observer"}), "missing required key 'observers[0].file'");
  EXPECT_EQ(buildError(kValid, {"observers+=test_observer", "observers.0.file=seen.txt"}), "");
  // What cannot be added says why.
  expectHas(buildError(kValid, {"odometry+=test_odometry"}), "'odometry' is one stage, not a list: choose its plugin with odometry.plugin=NAME");
  expectHas(buildError(kValid, {"exporters+={enabled: true}"}), "give a plugin name or {plugin: NAME, key: value, ...}");
  expectHas(buildError(kValid, {"observer+=test_observer"}), "unknown stage 'observer' (did you mean 'observers'?)");
}

TEST(ConfigErrors, StageGivenTwice) {
  std::string file;
  const std::string e = buildError(kValid + "source: {plugin: test_source}\n", {}, &file);
  expectHas(e, file + ":4:1: error: 'source' is given twice");
}

TEST(ConfigErrors, BadStageShapes) {
  expectHas(buildError(kValid + "exporters: {plugin: test_exporter}\n"), "'exporters': expected a list of stages");
  expectHas(buildError("source: test_source\nodometry: {plugin: test_odometry}\n"), "'source': expected a mapping");
  expectHas(buildError(kValid + "run: {queue_dept: 3}\n"), "unknown key 'run.queue_dept' (did you mean 'queue_depth'?)");
  expectHas(buildError(kValid + "run: {overlap_stages: sometimes}\n"), "'run.overlap_stages': wrong type: expected true or false");
  EXPECT_EQ(buildError(kValid + "run: {overlap_stages: false}\n"), "");
}

TEST(ConfigErrors, OverridesApplyAndTheirErrorsNameTheCommandLine) {
  EXPECT_EQ(buildError(kValid, {"source.scans=7", "odometry.speed=2.5"}), "");
  expectHas(buildError(kValid, {"source.scans=abc"}), "command line (--set source.scans=abc): error: 'source.scans': wrong type");
  expectHas(buildError(kValid, {"integrater.voxel_size=0.1"}), "unknown stage 'integrater' (did you mean 'integrator'?)");
  expectHas(buildError(kValid, {"source.scanz=2"}), "unknown key 'source.scanz' (did you mean 'scans'?)");
  expectHas(buildError(kValid, {"novalue"}), "an override has the form stage.key=value");
  expectHas(buildError(kValid + "exporters: [{plugin: test_exporter}]\n", {"exporters.test_exportr.file=x"}),
            "no entry with plugin 'test_exportr' in 'exporters' (did you mean 'test_exporter'?)");
  EXPECT_EQ(buildError(kValid + "exporters: [{plugin: test_exporter}]\n", {"exporters.0.file=x.txt"}), "");
  EXPECT_EQ(buildError(kValid + "exporters: [{plugin: test_exporter}]\n", {"exporters.test_exporter.enabled=false"}), "");
  expectHas(buildError(kValid, {"odometry.plugin=test_odometr"}), "unknown plugin 'test_odometr'");
}

TEST(ConfigVariants, ABaseWithSetOverridesIsAPipeline) {
  TempDir dir;
  writeFile(dir.file("base.yaml"), kValid);
  writeFile(dir.file("variant.yaml"), "base: base.yaml\ndescription: fewer scans\nset:\n  - source.scans=2\n");
  const PipelineConfig cfg = loadPipelineConfig(dir.file("variant.yaml"), {});
  EXPECT_EQ(cfg.name, "variant");
  EXPECT_EQ(cfg.description, "fewer scans");
  const auto sources = cfg.stagesOf(StageKind::DataSource);
  ASSERT_EQ(sources.size(), 1u);
  EXPECT_EQ(sources[0]->params.at("scans").value.as<int>(), 2);
  EXPECT_NO_THROW(buildPipeline(cfg, registry(), ""));
}

TEST(ConfigErrors, OnlyRegularFilesOfSaneSizeAreReadAsYaml) {
  // A FIFO hung the reader, /dev/zero grew to gigabytes; a folder said only "bad file".
  TempDir dir;
  const std::string fifo = dir.file("pipe.yaml");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& f : {fifo, std::string("/dev/zero"), dir.file("")}) {
    try {
      loadPipelineConfig(f, {});
      ADD_FAILURE() << f << ": no error";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("is not a regular file"), std::string::npos) << e.what();
    }
  }
  // A 16 MiB flow list took 4 GB and 11 s to parse: the limit is 1 MiB.
  writeFile(dir.file("huge.yaml"), "# " + std::string(1u << 20, 'x') + "\n");
  try {
    loadPipelineConfig(dir.file("huge.yaml"), {});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than 1 MiB"), std::string::npos) << e.what();
  }
}

TEST(ConfigErrors, DeeplyNestedYamlIsRefusedSayingSo) {
  // 500 levels made yaml-cpp say only "bad file"; 100 levels parsed and would be walked.
  TempDir dir;
  for (const int levels : {65, 100, 600, 5000}) {
    const std::string f = dir.file("deep" + std::to_string(levels) + ".yaml");
    writeFile(f, "name: x\nrun: " + std::string(levels, '[') + std::string(levels, ']') + "\n");
    try {
      loadPipelineConfig(f, {});
      ADD_FAILURE() << levels << ": no error";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("nested more than 64 levels deep"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  }
  // Block style, as a person would write it: 70 levels of mappings.
  std::string block = "name: x\nrun:\n";
  for (int i = 0; i < 70; ++i) block += std::string(2 * (i + 1), ' ') + "k" + std::to_string(i) + ":\n";
  expectHas(buildError(block + std::string(142, ' ') + "v\n"), "nested more than 64 levels deep");
  // 60 levels are not refused for their depth (the error is then about the key).
  const std::string shallow = buildError("name: x\nrun: {queue_depth: " + std::string(60, '[') + std::string(60, ']') + "}\n");
  EXPECT_EQ(shallow.find("nested"), std::string::npos) << shallow;
  EXPECT_NE(shallow.find("run.queue_depth"), std::string::npos) << shallow;
}

TEST(ConfigErrors, NanAndInfinityFailEveryRangeCheck) {
  // A comparison with NaN is false, so a check written as "x < lo || x > hi" lets NaN in.
  for (const std::string v : {".nan", ".inf", "-.inf"}) {
    for (const std::string key : {"run.camera_window", "run.reorder_window", "run.log_interval", "run.queue_depth",
                                   "map.voxel_size"}) {
      const std::string e = buildError(kValid, {key + "=" + v});
      EXPECT_NE(e, "") << key << "=" << v << " was accepted";
      expectHas(e, key);
    }
    // A plugin's own parameter (ranged and unranged numbers alike).
    expectHas(buildError(kValid, {"odometry.speed=" + v}), "odometry.speed");
  }
}

TEST(ConfigVariants, MistakesInAVariantNameTheVariantFile) {
  TempDir dir;
  writeFile(dir.file("base.yaml"), kValid);
  writeFile(dir.file("bad_key.yaml"), "base: base.yaml\nsource: {plugin: test_source}\n");
  writeFile(dir.file("bad_set.yaml"), "base: base.yaml\nset:\n  - sorce.scans=2\n");
  writeFile(dir.file("no_base.yaml"), "base: missing.yaml\n");
  auto error = [&](const std::string& f) {
    try {
      loadPipelineConfig(dir.file(f), {});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("bad_key.yaml").find("bad_key.yaml:2:1"), std::string::npos) << error("bad_key.yaml");
  EXPECT_NE(error("bad_set.yaml").find("bad_set.yaml:3:5"), std::string::npos) << error("bad_set.yaml");
  EXPECT_NE(error("bad_set.yaml").find("did you mean 'source'"), std::string::npos) << error("bad_set.yaml");
  EXPECT_NE(error("no_base.yaml").find("no such file"), std::string::npos) << error("no_base.yaml");
  EXPECT_NE(buildError("name: x\nset: [source.scans=2]\n").find("add base:"), std::string::npos);
  // A cycle of bases is named with its chain (it used to recurse until the stack ran out),
  // and so is a chain too deep to be meant.
  writeFile(dir.file("a.yaml"), "base: b.yaml\n");
  writeFile(dir.file("b.yaml"), "base: a.yaml\n");
  const std::string cycle = error("a.yaml");
  EXPECT_NE(cycle.find("b.yaml:1:7: error: 'base' makes a cycle: "), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("a.yaml -> "), std::string::npos) << cycle;
  for (int i = 0; i < 20; ++i) writeFile(dir.file("deep" + std::to_string(i) + ".yaml"), "base: deep" + std::to_string(i + 1) + ".yaml\n");
  writeFile(dir.file("deep20.yaml"), kValid);
  EXPECT_NE(error("deep0.yaml").find("'base' chains more than 16 files"), std::string::npos) << error("deep0.yaml");
  writeFile(dir.file("deep5.yaml"), kValid);  // five levels are fine
  EXPECT_EQ(error("deep0.yaml"), "");
}

TEST(ConfigErrors, TheMapOwnsTheVoxelSize) {
  TempDir d;
  const std::string file = d.file("p.yaml");
  writeFile(file, kValid + "map: {voxel_size: 0.05}\n");
  EXPECT_DOUBLE_EQ(loadPipelineConfig(file).map.voxel_size, 0.05);
  EXPECT_DOUBLE_EQ(loadPipelineConfig(file, {"map.voxel_size=0.2"}).map.voxel_size, 0.2);
  writeFile(file, kValid);
  EXPECT_DOUBLE_EQ(loadPipelineConfig(file).map.voxel_size, 0.1);  // the default
  expectHas(buildError(kValid + "map: {voxel_size: .nan}\n"), "'map.voxel_size': value nan is out of range [0.005, 5] m");
  expectHas(buildError(kValid, {"map.voxel_size=0.001"}), "--set map.voxel_size=0.001");
  expectHas(buildError(kValid + "map: {voxel_sise: 0.1}\n"), "unknown key 'map.voxel_sise' (did you mean 'voxel_size'?)");
  expectHas(buildError(kValid + "map: 0.1\n"), "'map': expected a mapping");
}

TEST(ConfigErrors, IntegratorVoxelSizeIsStillReadAsTheMapsDeprecatedName) {
  TempDir d;
  const std::string file = d.file("p.yaml");
  writeFile(file, kValid + "integrator: {plugin: semantic_tsdf, voxel_size: 0.07}\n");
  const PipelineConfig cfg = loadPipelineConfig(file);
  EXPECT_DOUBLE_EQ(cfg.map.voxel_size, 0.07);
  const auto integrators = cfg.stagesOf(StageKind::Integrator);
  ASSERT_EQ(integrators.size(), 1u);
  EXPECT_EQ(integrators[0]->params.count("voxel_size"), 0u);  // not handed to the plugin
  // On the command line too, also where the file names no integrator.
  writeFile(file, kValid);
  EXPECT_DOUBLE_EQ(loadPipelineConfig(file, {"integrator.voxel_size=0.3"}).map.voxel_size, 0.3);
  EXPECT_TRUE(loadPipelineConfig(file, {"integrator.voxel_size=0.3"}).stagesOf(StageKind::Integrator).empty());
  // Both names in one file must agree.
  expectHas(buildError(kValid + "map: {voxel_size: 0.1}\nintegrator: {plugin: semantic_tsdf, voxel_size: 0.2}\n"),
            "'integrator.voxel_size' (0.200000) contradicts 'map.voxel_size'");
}
