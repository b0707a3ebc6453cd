// Colouring modes and file loading for the viewers: no display needed.
#include <fstream>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "semesh/viewer/colouring.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "test_support.hpp"
#include "semesh/viewer/view_data.hpp"

using namespace semesh;
using namespace semesh::view;
using semesh::test::TempDir;

namespace {

/// Four vertices: two of class 0 (wall), one of class 3 (floor), one unlabelled.
ViewData fourVertices() {
  ViewData d;
  d.source = "four.ply";
  d.points = {{0, 0, 0}, {1, 0, 0.5}, {0, 1, 1}, {1, 1, 2}};
  d.properties["label"] = {0, 0, 3, 65535};
  d.properties["instance"] = {0, 7, 7, 9};
  d.properties["s_sem"] = {0.0f, 0.6f, 0.1f, 0.9f};
  d.properties["s_geom"] = {0.0f, 0.1f, 0.7f, 0.9f};
  return d;
}

}  // namespace

TEST(Colouring, LabelsTakeTheClassTableColoursAndTheLegendCountsThem) {
  const ClassTable ade = ClassTable::ade20k();
  ColourRequest req;
  req.mode = "label";
  req.classes = &ade;
  const Colouring c = colourVertices(fourVertices(), req);
  ASSERT_EQ(c.colours.size(), 4u);
  EXPECT_EQ(c.colours[0], ade.colourOf(0));
  EXPECT_EQ(c.colours[2], ade.colourOf(3));
  EXPECT_EQ(c.colours[3], kUnlabelledColour);
  ASSERT_EQ(c.legend.size(), 3u);
  EXPECT_EQ(c.legend[0].first, ade.nameOf(0));  // most vertices first
  EXPECT_EQ(c.counts.at(0), 2u);
  EXPECT_EQ(c.counts.at(-1), 1u);
  EXPECT_FALSE(c.scalar);
}

TEST(Colouring, CategoriesFollowBothThresholds) {
  ColourRequest req;
  req.mode = "category";
  const Colouring c = colourVertices(fourVertices(), req);
  EXPECT_EQ(c.colours[0], categoryColour(UncertaintyCategory::Certain));
  EXPECT_EQ(c.colours[1], categoryColour(UncertaintyCategory::SemanticOnly));
  EXPECT_EQ(c.colours[2], categoryColour(UncertaintyCategory::GeometricOnly));
  EXPECT_EQ(c.colours[3], categoryColour(UncertaintyCategory::Both));
  req.tau_sem = req.tau_geom = 0.95;
  for (const Rgb& rgb : colourVertices(fourVertices(), req).colours) EXPECT_EQ(rgb, categoryColour(UncertaintyCategory::Certain));
}

TEST(Colouring, ScalarModesRampOverTheirRange) {
  ColourRequest req;
  req.mode = "height";
  const Colouring h = colourVertices(fourVertices(), req);
  EXPECT_TRUE(h.scalar);
  EXPECT_DOUBLE_EQ(h.lo, 0.0);
  EXPECT_DOUBLE_EQ(h.hi, 2.0);
  EXPECT_EQ(h.colours[0], scalarRamp(0.0));
  EXPECT_EQ(h.colours[3], scalarRamp(1.0));
  req.mode = "s_geom";
  const Colouring g = colourVertices(fourVertices(), req);
  EXPECT_EQ(g.colours[2], scalarRamp(static_cast<double>(0.7f)));
  req.range = std::make_pair(0.0, 0.7);
  EXPECT_EQ(colourVertices(fourVertices(), req).colours[2], scalarRamp(1.0));
  req.mode = "instance";  // any property name works too; instance is categorical
  const Colouring i = colourVertices(fourVertices(), req);
  EXPECT_EQ(i.colours[1], i.colours[2]);
  EXPECT_NE(i.colours[1], i.colours[3]);
  EXPECT_EQ(i.colours[0], kNoValueGrey);
}

TEST(Colouring, TheInstanceLegendCountsObjectsPerClass) {
  // Three benches (69) and one column (42), walls (0) in no instance; 40 bench objects
  // besides would once have listed "instance 24 ... 19 more".
  ViewData d;
  d.source = "objects.ply";
  auto& label = d.properties["label"];
  auto& instance = d.properties["instance"];
  auto add = [&](float l, float id, int n) {
    for (int k = 0; k < n; ++k) {
      d.points.emplace_back(0.0f, 0.0f, 0.0f);
      label.push_back(l);
      instance.push_back(id);
    }
  };
  add(0, 0, 50);
  for (int b = 0; b < 43; ++b) add(69, static_cast<float>(10 + b), 3);
  add(42, 7, 20);
  add(0, 7, 2);  // a column's stray wall vertices: the column is still a column
  ColourRequest req;
  req.mode = "instance";
  const Colouring c = colourVertices(d, req);
  EXPECT_EQ(c.title, "44 objects");
  ASSERT_EQ(c.legend.size(), 3u);
  EXPECT_EQ(c.legend[0].first, "bench: 43 objects");
  EXPECT_EQ(c.legend[1].first, "column: 1 object");
  EXPECT_EQ(c.legend[1].second, ClassTable::ade20k().colourOf(42));
  EXPECT_EQ(c.legend[2].first, "in no object (stuff, remainder)");
  EXPECT_EQ(c.more, 0u);
  // Summed over pieces (the live viewer's blocks), the legend is the same.
  Colouring sum;
  addCounts(c, sum);
  fillLegend(req, sum);
  EXPECT_EQ(sum.legend, c.legend);
  // Without labels the instances are listed by id.
  d.properties.erase("label");
  const Colouring by_id = colourVertices(d, req);
  ASSERT_GE(by_id.legend.size(), 2u);
  EXPECT_EQ(by_id.legend[0].first, "no instance");
  EXPECT_EQ(by_id.legend[1].first, "instance 7");
}

TEST(Colouring, AMissingPropertyIsNamedWithTheFile) {
  ViewData d = fourVertices();
  d.properties.erase("s_geom");
  ColourRequest req;
  req.mode = "s_geom";
  try {
    colourVertices(d, req);
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("four.ply"), std::string::npos) << m;
    EXPECT_NE(m.find("'s_geom'"), std::string::npos) << m;
    EXPECT_NE(m.find("label"), std::string::npos) << "lists what the file has: " << m;
  }
  req.mode = "rgb";
  EXPECT_THROW(colourVertices(d, req), DataError);
  req.mode = "error";
  EXPECT_THROW(colourVertices(d, req), DataError);
  req.mode = "no_such_property";
  EXPECT_THROW(colourVertices(d, req), DataError);
}

TEST(Colouring, ADefaultModeTheFileCannotGiveFallsBack) {
  ViewData d = fourVertices();
  d.properties.erase("label");
  ColourRequest req;  // mode label
  EXPECT_THROW(colourVertices(d, req), DataError);  // asked for: refused, naming the file
  req.fall_back = true;
  EXPECT_EQ(effectiveMode(d, req), "height");
  const Colouring by_height = colourVertices(d, req);
  EXPECT_TRUE(by_height.scalar);
  EXPECT_EQ(by_height.title, "height");
  EXPECT_NE(by_height.colours[0], by_height.colours[3]);  // z 0 and 2
  d.rgb = {{{255, 0, 0}}, {{0, 255, 0}}, {{0, 0, 255}}, {{9, 9, 9}}};
  EXPECT_EQ(effectiveMode(d, req), "rgb");
  EXPECT_EQ(colourVertices(d, req).colours[1], (Rgb{{0, 255, 0}}));
  // A file that has labels keeps them.
  EXPECT_EQ(effectiveMode(fourVertices(), req), "label");
}

TEST(ViewData, ReadsAKittiBinAndRefusesATruncatedOne) {
  TempDir dir;
  const float records[8] = {1, 2, 3, 0.5f, -4, 5, 6, 0.25f};
  {
    std::ofstream out(dir.file("000000.bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(records), sizeof records);
  }
  const ViewData d = loadViewData(dir.file("000000.bin"));
  ASSERT_EQ(d.points.size(), 2u);
  EXPECT_EQ(d.points[1], Eigen::Vector3f(-4, 5, 6));
  EXPECT_FLOAT_EQ(d.property("intensity", "test")[0], 0.5f);
  {
    std::ofstream out(dir.file("cut.bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(records), 20);
  }
  try {
    loadViewData(dir.file("cut.bin"));
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16 bytes"), std::string::npos) << e.what();
  }
}

TEST(ViewData, ReadsOurPlyAPcdWithLabelsAndAnObj) {
  TempDir dir;
  SemanticMesh m;
  for (int i = 0; i < 4; ++i) {
    MeshVertex v{};
    v.x = static_cast<float>(i & 1);
    v.y = static_cast<float>(i >> 1);
    v.z = 0;
    v.r = 10;
    v.g = 20;
    v.b = 30;
    v.label = static_cast<std::uint16_t>(i < 2 ? 0 : 3);
    v.instance = 5;
    v.s_sem = 0.25f;
    v.s_geom = 0.5f;
    m.vertices.push_back(v);
  }
  m.faces = {{{0, 1, 2}}, {{1, 3, 2}}};
  m.face_label = {0, 3};
  m.face_instance = {5, 5};
  writeSemanticMeshPly(dir.file("m.ply"), m);
  const ViewData ply = loadViewData(dir.file("m.ply"));
  EXPECT_EQ(ply.points.size(), 4u);
  EXPECT_EQ(ply.triangles.size(), 2u);
  EXPECT_EQ(ply.property("label", "test")[2], 3.0f);
  EXPECT_FLOAT_EQ(ply.property("s_geom", "test")[0], 0.5f);
  ASSERT_EQ(ply.rgb.size(), 4u);
  EXPECT_EQ(ply.rgb[0], (Rgb{{10, 20, 30}}));

  pcl::PointCloud<pcl::PointXYZL> cloud;
  for (int i = 0; i < 3; ++i) {
    pcl::PointXYZL p;
    p.x = static_cast<float>(i);
    p.y = p.z = 0;
    p.label = static_cast<std::uint32_t>(10 + i);
    cloud.push_back(p);
  }
  pcl::PointXYZL bad;
  bad.x = NAN;
  bad.y = bad.z = 0;
  bad.label = 1;
  cloud.push_back(bad);
  pcl::io::savePCDFileBinary(dir.file("c.pcd"), cloud);
  const ViewData pcd = loadViewData(dir.file("c.pcd"));
  EXPECT_EQ(pcd.points.size(), 3u);
  EXPECT_EQ(pcd.skipped_points, 1u);
  EXPECT_TRUE(pcd.triangles.empty());
  EXPECT_EQ(pcd.property("label", "test")[2], 12.0f);

  semesh::test::writeFile(dir.file("t.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const ViewData obj = loadViewData(dir.file("t.obj"));
  EXPECT_EQ(obj.points.size(), 4u);
  EXPECT_EQ(obj.triangles.size(), 2u) << "the quad is split into two triangles";

  semesh::test::writeFile(dir.file("x.stl"), "solid");
  EXPECT_THROW(loadViewData(dir.file("x.stl")), DataError);
  EXPECT_THROW(loadViewData(dir.file("missing.ply")), DataError);
  semesh::test::writeFile(dir.file("broken.pcd"), "# .PCD v0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA binary\n");
  EXPECT_THROW(loadViewData(dir.file("broken.pcd")), DataError);
}
