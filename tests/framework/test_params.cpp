#include <gtest/gtest.h>

#include "semesh/params.hpp"

using namespace semesh;

namespace {

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("voxel_size", 0.1, "voxel edge [m]").range(0.005, 5.0),
          ParamSpec::integer("k", 4, "histogram slots").range(1, 16),
          ParamSpec::boolean("semantics", true, "use labels"),
          ParamSpec::text("weighting", "constant", "weight mode").oneOf({"constant", "inv_z2", "inv_r2"}),
          ParamSpec::path("file", "data/x.bin", "a file"),
          ParamSpec::realList("buckets", {10.0, 30.0}, "range bucket edges [m]").range(0, 1000),
          ParamSpec::text("topic", "", "needed").mandatory()};
}

std::map<std::string, ParamSource> given(std::map<std::string, std::string> kv) {
  std::map<std::string, ParamSource> out;
  int line = 3;
  for (auto& [k, v] : kv) out[k] = ParamSource{YAML::Load(v), SourceLocation{"p.yaml", line++, 5, ""}, "/base"};
  return out;
}

std::string errorOf(std::map<std::string, std::string> kv) {
  try {
    ParamSet::validate(schema(), given(std::move(kv)), "integrator", SourceLocation{"p.yaml", 2, 1, ""});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Params, DefaultsFillMissingKeysAndTypedGettersWork) {
  const ParamSet p = ParamSet::validate(schema(), given({{"topic", "/points"}, {"k", "8"}}), "integrator",
                                        SourceLocation{"p.yaml", 2, 1, ""});
  EXPECT_DOUBLE_EQ(p.getDouble("voxel_size"), 0.1);
  EXPECT_EQ(p.getInt("k"), 8);
  EXPECT_TRUE(p.getBool("semantics"));
  EXPECT_EQ(p.getString("weighting"), "constant");
  EXPECT_EQ(p.getStringList("buckets").size(), 2u);
  EXPECT_EQ(p.getDoubleList("buckets")[1], 30.0);
  EXPECT_TRUE(p.isGiven("k"));
  EXPECT_FALSE(p.isGiven("voxel_size"));
  EXPECT_EQ(p.getString("topic"), "/points");
}

TEST(Params, RelativePathsResolveAgainstTheFileThatSetThem) {
  const ParamSet p = ParamSet::validate(schema(), given({{"topic", "t"}, {"file", "rec/a.bag"}}), "source",
                                        SourceLocation{"p.yaml", 2, 1, ""});
  EXPECT_EQ(p.getPath("file"), "/base/rec/a.bag");
}

TEST(Params, UnknownKeyNamesLineAndSuggests) {
  const std::string e = errorOf({{"topic", "t"}, {"voxel_sise", "0.05"}});
  EXPECT_NE(e.find("p.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'integrator.voxel_sise'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'voxel_size'"), std::string::npos) << e;
}

TEST(Params, MissingRequiredKeyIsNamed) {
  const std::string e = errorOf({});
  EXPECT_NE(e.find("p.yaml:2:1"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key 'integrator.topic'"), std::string::npos) << e;
}

TEST(Params, WrongTypeIsNamed) {
  const std::string e = errorOf({{"topic", "t"}, {"voxel_size", "fine"}});
  EXPECT_NE(e.find("'integrator.voxel_size': wrong type: expected float, got 'fine'"), std::string::npos) << e;
  EXPECT_NE(errorOf({{"topic", "t"}, {"k", "2.5"}}).find("expected int"), std::string::npos);
  EXPECT_NE(errorOf({{"topic", "t"}, {"semantics", "maybe"}}).find("expected bool"), std::string::npos);
  EXPECT_NE(errorOf({{"topic", "t"}, {"buckets", "5"}}).find("expected a list of float"), std::string::npos);
  EXPECT_NE(errorOf({{"topic", "[1, 2]"}}).find("expected string, got a list"), std::string::npos);
}

TEST(Params, OutOfRangeIsNamed) {
  const std::string e = errorOf({{"topic", "t"}, {"voxel_size", "-1"}});
  EXPECT_NE(e.find("'integrator.voxel_size': value -1 is out of range [0.005, 5]"), std::string::npos) << e;
  EXPECT_NE(errorOf({{"topic", "t"}, {"buckets", "[1, -3]"}}).find("element 1: value -3 is out of range"), std::string::npos);
}

TEST(Params, ChoicesAreEnforcedWithSuggestion) {
  const std::string e = errorOf({{"topic", "t"}, {"weighting", "inv_z"}});
  EXPECT_NE(e.find("is not one of constant, inv_z2, inv_r2"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'inv_z2'"), std::string::npos) << e;
}

TEST(Params, PluginChecksReportTheKeysLocation) {
  const ParamSet p = ParamSet::validate(schema(), given({{"topic", "t"}}), "integrator", SourceLocation{"p.yaml", 2, 1, ""});
  const ConfigError e = p.error("topic", "no such topic in the bag");
  EXPECT_NE(std::string(e.what()).find("p.yaml:3:5"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("'integrator.topic': no such topic"), std::string::npos) << e.what();
}
