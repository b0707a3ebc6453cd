// The class table: the built-in ADE20K rules the label-aware TSDF reads (truncation
// multipliers, which classes fuse without the behind-surface drop-off), overrides from a
// file, and errors that name the file and line.
#include <cmath>

#include <gtest/gtest.h>

#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/colour_maps.hpp"
#include "test_support.hpp"

using namespace semesh;

namespace {

const ClassInfo& byName(const ClassTable& t, const std::string& name) {
  const auto id = t.idOf(name);
  EXPECT_TRUE(id.has_value()) << name;
  return *t.find(*id);
}

}  // namespace

TEST(ClassTable, BuiltInRulesTightenThinClassesAndSpareFloorsTheDropOff) {
  const ClassTable t = ClassTable::ade20k();
  for (const char* thin : {"railing", "bannister", "column", "stairs", "step", "bench"}) {
    EXPECT_DOUBLE_EQ(byName(t, thin).truncation_multiplier, 0.5) << thin;
    EXPECT_TRUE(byName(t, thin).drop_off) << thin;
  }
  EXPECT_DOUBLE_EQ(byName(t, "wall").truncation_multiplier, 1.0);
  EXPECT_DOUBLE_EQ(byName(t, "floor").truncation_multiplier, 1.0);
  EXPECT_TRUE(byName(t, "wall").drop_off);
  EXPECT_FALSE(byName(t, "floor").drop_off);
  EXPECT_FALSE(byName(t, "ceiling").drop_off);
  for (const char* thin : {"railing", "bannister", "pole"}) EXPECT_TRUE(byName(t, thin).thin) << thin;
  for (const char* wide : {"wall", "column", "bench"}) EXPECT_FALSE(byName(t, wide).thin) << wide;
  for (const char* up : {"road", "rug", "grass"}) EXPECT_EQ(byName(t, up).facing, Facing::Up) << up;
  EXPECT_EQ(byName(t, "ceiling").facing, Facing::Down);
  for (const char* any : {"wall", "floor", "stairs", "column"}) EXPECT_EQ(byName(t, any).facing, Facing::Any) << any;
}

TEST(ClassTable, AHallsClassesAndUnlabelledLookDifferent) {
  const ClassTable t = ClassTable::ade20k();
  std::vector<std::pair<std::string, std::array<std::uint8_t, 3>>> shown{{"unlabelled", kUnlabelledColour}};
  for (const char* name : {"wall", "floor", "ceiling", "windowpane", "door", "railing", "column", "stairs", "bench"})
    shown.emplace_back(name, byName(t, name).rgb);
  for (std::size_t i = 0; i < shown.size(); ++i)
    for (std::size_t j = i + 1; j < shown.size(); ++j) {
      double d2 = 0;
      for (std::size_t k = 0; k < 3; ++k) d2 += std::pow(double(shown[i].second[k]) - double(shown[j].second[k]), 2);
      EXPECT_GT(std::sqrt(d2), 60.0) << shown[i].first << " and " << shown[j].first << " look alike";
    }
}

TEST(ClassTable, AFileOverridesTheBuiltInRules) {
  test::TempDir dir;
  test::writeFile(dir.file("c.yaml"),
                  "base: ade20k\nclasses:\n  - {id: 0, truncation: 1.2}\n  - {id: 3, truncation: 1.2, drop_off: true}\n"
                  "  - {id: 69, drop_off: false, thin: true}\n  - {id: 38, thin: false}\n  - {id: 5, faces: any}\n"
                  "  - {id: 53, faces: up}\n");
  const ClassTable t = ClassTable::load(dir.file("c.yaml"));
  EXPECT_DOUBLE_EQ(byName(t, "wall").truncation_multiplier, 1.2);
  EXPECT_TRUE(byName(t, "floor").drop_off);
  EXPECT_DOUBLE_EQ(byName(t, "bench").truncation_multiplier, 0.5);  // kept from the base
  EXPECT_FALSE(byName(t, "bench").drop_off);
  EXPECT_TRUE(byName(t, "bench").thin);
  EXPECT_FALSE(byName(t, "railing").thin);
  EXPECT_TRUE(byName(t, "bannister").thin);     // untouched entries keep the built-in rule
  EXPECT_FALSE(byName(t, "ceiling").drop_off);
  EXPECT_EQ(byName(t, "ceiling").facing, Facing::Any);
  EXPECT_EQ(byName(t, "stairs").facing, Facing::Up);
  EXPECT_EQ(byName(t, "road").facing, Facing::Up);  // kept from the base
}

TEST(ClassTable, BadRulesNameTheFileAndLine) {
  test::TempDir dir;
  auto message = [&](const std::string& text) {
    test::writeFile(dir.file("bad.yaml"), text);
    try {
      ClassTable::load(dir.file("bad.yaml"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string drop = message("base: ade20k\nclasses:\n  - {id: 3, drop_off: sometimes}\n");
  EXPECT_NE(drop.find("bad.yaml:3"), std::string::npos) << drop;
  EXPECT_NE(drop.find("drop_off"), std::string::npos) << drop;
  const std::string thin = message("base: ade20k\nclasses:\n  - {id: 38, thin: maybe}\n");
  EXPECT_NE(thin.find("bad.yaml:3"), std::string::npos) << thin;
  EXPECT_NE(thin.find("'classes[0].thin': expected true or false"), std::string::npos) << thin;
  const std::string faces = message("base: ade20k\nclasses:\n  - {id: 5, faces: sideways}\n");
  EXPECT_NE(faces.find("bad.yaml:3"), std::string::npos) << faces;
  EXPECT_NE(faces.find("'classes[0].faces': expected up, down or any (got 'sideways')"), std::string::npos) << faces;
  const std::string trunc = message("base: ade20k\nclasses:\n  - {id: 38, truncation: -1}\n");
  EXPECT_NE(trunc.find("bad.yaml:3"), std::string::npos) << trunc;
  EXPECT_NE(trunc.find("must be positive"), std::string::npos) << trunc;
}
