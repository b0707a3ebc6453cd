#include <cstdlib>

#include <gtest/gtest.h>

#include "semesh/host/plugin_registry.hpp"
#include "test_support.hpp"

using namespace semesh;
namespace fs = boost::filesystem;

TEST(Plugins, DiscoversTestPluginsWithKindsAndSchemas) {
  PluginRegistry r({SEMESH_TEST_PLUGIN_DIR});
  const PluginInfo* src = r.find("test_source");
  ASSERT_NE(src, nullptr);
  EXPECT_EQ(src->kind, StageKind::DataSource);
  EXPECT_EQ(src->abi_version, kPluginAbiVersion);
  EXPECT_TRUE(src->rejected_because.empty());
  bool has_scans = false;
  for (const auto& s : src->schema) has_scans = has_scans || (s.key == "scans" && s.type == ParamType::Int && s.default_yaml == "5");
  EXPECT_TRUE(has_scans);
  ASSERT_NE(r.find("test_odometry"), nullptr);
  EXPECT_EQ(r.find("test_odometry")->kind, StageKind::Odometry);
  ASSERT_NE(r.find("test_exporter"), nullptr);
  EXPECT_EQ(r.find("test_exporter")->kind, StageKind::Exporter);
}

TEST(Plugins, CreatesAWorkingStageFromTheDescriptor) {
  PluginRegistry r({SEMESH_TEST_PLUGIN_DIR});
  const PluginInfo& info = r.require("test_source", StageKind::DataSource, SourceLocation{"x", 1, 1, ""});
  const ParamSet params = ParamSet::validate(info.schema, {}, "source", SourceLocation{});
  const Calibration calib;
  const ClassTable classes = ClassTable::ade20k();  // both outlive the stage
  auto stage = info.descriptor->create(StageInit{params, calib, classes, ""});
  auto* source = dynamic_cast<DataSource*>(stage.get());
  ASSERT_NE(source, nullptr);
  SensorEvent e;
  std::size_t scans = 0;
  while (source->next(e)) scans += std::holds_alternative<LidarScan>(e) ? 1 : 0;
  EXPECT_EQ(scans, 5u);
}

TEST(Plugins, RejectsAMismatchedAbiAndSaysWhy) {
  PluginRegistry r({SEMESH_TEST_PLUGIN_DIR});
  const PluginInfo* p = r.find("test_wrong_abi");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->descriptor, nullptr);
  EXPECT_EQ(p->abi_version, 0);
  EXPECT_NE(p->rejected_because.find("built for plugin ABI 0"), std::string::npos) << p->rejected_because;
}

TEST(Plugins, EarlierFolderWinsAndBrokenFilesAreReported) {
  test::TempDir dir;
  fs::copy_file(fs::path(SEMESH_TEST_PLUGIN_DIR) / "libsemesh_plugin_test_source.so", dir.file("libsemesh_plugin_test_source.so"));
  test::writeFile(dir.file("libsemesh_plugin_broken.so"), "not a shared library");
  test::writeFile(dir.file("unrelated.so"), "ignored: not named like a plugin");
  PluginRegistry r({SEMESH_TEST_PLUGIN_DIR, dir.str()});
  const PluginInfo* p = r.find("test_source");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(fs::path(p->file).parent_path(), fs::path(SEMESH_TEST_PLUGIN_DIR));
  ASSERT_EQ(p->shadowed_files.size(), 1u);
  ASSERT_EQ(r.loadFailures().size(), 1u);
  EXPECT_NE(r.loadFailures()[0].first.find("libsemesh_plugin_broken.so"), std::string::npos);
}

TEST(Plugins, FindingAPluginLoadsOnlyItsOwnFile) {
  PluginRegistry r({SEMESH_TEST_PLUGIN_DIR});
  EXPECT_EQ(r.loadedFileCount(), 0u);  // making the registry lists files, loads none
  ASSERT_NE(r.find("test_source"), nullptr);
  EXPECT_EQ(r.loadedFileCount(), 1u);
  ASSERT_NE(r.find("test_odometry"), nullptr);
  EXPECT_EQ(r.loadedFileCount(), 2u);
  const std::size_t files = r.all().size();  // listing them all loads every file
  EXPECT_GT(files, 2u);
  EXPECT_GT(r.loadedFileCount(), 2u);
}

TEST(Plugins, APluginInAFileNamedOtherwiseIsStillFound) {
  test::TempDir dir;
  fs::copy_file(fs::path(SEMESH_TEST_PLUGIN_DIR) / "libsemesh_plugin_test_source.so", dir.file("libsemesh_plugin_renamed.so"));
  PluginRegistry r({dir.str()});
  const PluginInfo* p = r.find("test_source");  // no file of that name: every file is read
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(fs::path(p->file).filename(), "libsemesh_plugin_renamed.so");
  EXPECT_EQ(r.find("renamed"), nullptr);  // the file's name is not the plugin's
  // The same answers when the file named after the plugin is the one read first.
  PluginRegistry s({dir.str()});
  EXPECT_EQ(s.find("renamed"), nullptr);
  ASSERT_NE(s.find("test_source"), nullptr);
  EXPECT_EQ(s.find("test_source")->file, p->file);
}

TEST(Plugins, SearchPathIsBuildTreeThenInstallThenEnvironment) {
  setenv("SEMESH_PLUGIN_PATH", "/nonexistent/a:/nonexistent/b", 1);
  const auto path = PluginRegistry::defaultSearchPath();
  unsetenv("SEMESH_PLUGIN_PATH");
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(fs::path(path[0]), (fs::path(SEMESH_BINARY_DIR) / "lib" / "semesh" / "plugins").lexically_normal());
  EXPECT_EQ(path[path.size() - 2], "/nonexistent/a");
  EXPECT_EQ(path.back(), "/nonexistent/b");
}
