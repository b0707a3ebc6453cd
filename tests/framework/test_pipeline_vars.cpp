// Pipeline variables: a file names its recording folder once (`vars`), uses it as
// ${name} anywhere, and a user points it elsewhere with --set vars.name=DIR.
#include <gtest/gtest.h>

#include <boost/filesystem.hpp>

#include "semesh/host/config.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::TempDir;
using semesh::test::writeFile;
namespace fs = boost::filesystem;

namespace {

const StageConfig& stage(const PipelineConfig& cfg, StageKind kind) {
  const auto stages = cfg.stagesOf(kind);
  EXPECT_EQ(stages.size(), 1u);
  return *stages.at(0);
}

/// A path parameter as a stage would resolve it.
std::string pathParam(const StageConfig& s, const std::string& key) {
  const ParamSource& p = s.params.at(key);
  fs::path path(p.value.Scalar());
  if (path.is_relative()) path = fs::path(p.base_dir) / path;
  return path.lexically_normal().string();
}

std::string errorOf(const std::string& file, const std::vector<std::string>& overrides = {}) {
  try {
    loadPipelineConfig(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kPipeline =
    "# a comment may say ${anything}\n"
    "vars:\n"
    "  recording: ../rec\n"
    "calibration: {lidar_imu: ${recording}/lidar_imu.yaml}\n"
    "source:\n"
    "  plugin: test_source\n"
    "  path: ${recording}/recording.bag   # and so may this one: ${nothing}\n"
    "odometry: {plugin: test_odometry, path: '${recording}/gt.tum'}\n";

}  // namespace

TEST(PipelineVars, ExpandInBlockFlowAndQuotedValuesRelativeToTheFile) {
  TempDir d;
  fs::create_directories(d.file("configs"));
  writeFile(d.file("configs/p.yaml"), kPipeline);
  const PipelineConfig cfg = loadPipelineConfig(d.file("configs/p.yaml"));
  const std::string rec = fs::path(d.file("rec")).lexically_normal().string();
  EXPECT_EQ(cfg.lidar_imu_file, rec + "/lidar_imu.yaml");
  EXPECT_EQ(pathParam(stage(cfg, StageKind::DataSource), "path"), rec + "/recording.bag");
  EXPECT_EQ(pathParam(stage(cfg, StageKind::Odometry), "path"), rec + "/gt.tum");
  EXPECT_EQ(cfg.vars.at("recording"), rec);
}

TEST(PipelineVars, CommandLineValueIsRelativeToTheCurrentFolder) {
  TempDir d;
  fs::create_directories(d.file("configs"));
  writeFile(d.file("configs/p.yaml"), kPipeline);
  const fs::path cwd = fs::current_path();
  fs::create_directories(d.file("work"));
  fs::current_path(d.file("work"));
  const PipelineConfig cfg = loadPipelineConfig(d.file("configs/p.yaml"), {"vars.recording=mine", "odometry.path=${recording}/other.tum"});
  fs::current_path(cwd);
  const std::string mine = fs::path(d.file("work/mine")).lexically_normal().string();
  EXPECT_EQ(cfg.lidar_imu_file, mine + "/lidar_imu.yaml");
  EXPECT_EQ(pathParam(stage(cfg, StageKind::DataSource), "path"), mine + "/recording.bag");
  EXPECT_EQ(pathParam(stage(cfg, StageKind::Odometry), "path"), mine + "/other.tum");
}

TEST(PipelineVars, VariantSetsTheBasesVariable) {
  TempDir d;
  fs::create_directories(d.file("configs"));
  writeFile(d.file("configs/p.yaml"), kPipeline);
  fs::create_directories(d.file("grid"));
  writeFile(d.file("grid/v.yaml"), "base: ../configs/p.yaml\nset: [vars.recording=../rec2, 'odometry.path=${recording}/x.tum']\n");
  const PipelineConfig cfg = loadPipelineConfig(d.file("grid/v.yaml"));
  const std::string rec2 = fs::path(d.file("rec2")).lexically_normal().string();
  EXPECT_EQ(pathParam(stage(cfg, StageKind::DataSource), "path"), rec2 + "/recording.bag");
  EXPECT_EQ(pathParam(stage(cfg, StageKind::Odometry), "path"), rec2 + "/x.tum");
}

TEST(PipelineVars, ErrorsNameTheFileLineAndTheKnownVariables) {
  TempDir d;
  writeFile(d.file("p.yaml"), "vars: {recording: rec}\nsource: {plugin: test_source, path: ${recordng}/a.bag}\n");
  const std::string unknown = errorOf(d.file("p.yaml"));
  EXPECT_NE(unknown.find(d.file("p.yaml") + ":2:"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("unknown variable '${recordng}'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("did you mean 'recording'"), std::string::npos) << unknown;

  writeFile(d.file("q.yaml"), "vars: {recording: rec}\nsource: {plugin: test_source, path: ${recording}/a.bag}\n");
  const std::string not_defined = errorOf(d.file("q.yaml"), {"vars.recordings=x"});
  EXPECT_NE(not_defined.find("--set vars.recordings=x"), std::string::npos) << not_defined;
  EXPECT_NE(not_defined.find("has no variable 'recordings'"), std::string::npos) << not_defined;
  EXPECT_NE(not_defined.find("its vars: recording"), std::string::npos) << not_defined;

  writeFile(d.file("r.yaml"), "vars: [rec]\nsource: {plugin: test_source}\n");
  EXPECT_NE(errorOf(d.file("r.yaml")).find("'vars': expected a mapping"), std::string::npos) << errorOf(d.file("r.yaml"));
  writeFile(d.file("s.yaml"), "vars: {rec: a}\nsource:\n  plugin: test_source\n  path: ${rec/a.bag\n");
  EXPECT_NE(errorOf(d.file("s.yaml")).find("without a closing"), std::string::npos) << errorOf(d.file("s.yaml"));
}
