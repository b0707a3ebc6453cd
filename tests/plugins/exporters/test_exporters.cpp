// The exporters, each read back by a reader semesh does not contain: Open3D (Debian's
// python3-open3d) for PLY and OBJ, three.js's USDLoader (npm `three`, in Node) for USD.
#include <algorithm>
#include <fstream>
#include <map>

#include <boost/filesystem.hpp>

#include <boost/crc.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "analytic_map.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/util/ply.hpp"
#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::runCommand;
using semesh::test::TempDir;

namespace {

/// Class names with spaces, punctuation and non-ASCII characters, as users' tables have.
ClassTable awkwardClasses() {
  ClassTable t = ClassTable::ade20k();
  t.set(ClassInfo{1, "chest of drawers", {{200, 30, 30}}, true, 1.0});
  t.set(ClassInfo{2, "S\xC3\xA4ule (Marmor)", {{30, 30, 200}}, true, 1.0});
  return t;
}

/// A sphere meshed by marching_cubes: class 1 / instance 11 for x < 0, class 2 / 12 else.
SemanticMesh twoClassSphere(double voxel = 0.1) {
  SemanticMap map(voxel);
  const BlockIndexSet changed =
      test::fill(map, [](const Eigen::Vector3d& p) { return test::sphere(p, Eigen::Vector3d(0.01, 0.02, 0.03), 0.7); },
                 Eigen::Vector3d::Constant(-1.0), Eigen::Vector3d::Constant(1.0), 0.3);
  auto mc = test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", "{update_every: 1}", Calibration{}, awkwardClasses());
  RunReport report;
  mc->start(report);
  mc->update(map, changed);
  return mc->mesh();
}

void exportWith(const std::string& plugin, const std::string& params, const SemanticMesh& mesh, const std::string& dir) {
  auto e = test::makeStage<Exporter>(StageKind::Exporter, plugin, params, Calibration{}, awkwardClasses());
  RunReport report;
  e->start(report);
  e->prepare(dir);
  ExportInput in;
  in.mesh = &mesh;
  in.out_dir = dir;
  e->write(in);
}

std::string open3dPython() { return test::pythonWith("open3d"); }

nlohmann::json open3dRead(const std::string& file) {
  const std::string script =
      "import json, sys, open3d as o3d\n"
      "m = o3d.io.read_triangle_mesh(sys.argv[1])\n"
      "print(json.dumps({'vertices': len(m.vertices), 'triangles': len(m.triangles), "
      "'normals': m.has_vertex_normals(), 'colors': m.has_vertex_colors()}))\n";
  TempDir d;
  test::writeFile(d.file("read.py"), script);
  const auto r = runCommand(open3dPython() + " " + d.file("read.py") + " " + file);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto brace = r.output.rfind('{');
  return brace == std::string::npos ? nlohmann::json{} : nlohmann::json::parse(r.output.substr(brace));
}

nlohmann::json threeRead(const std::string& file) {
  const std::string reader = std::string(SEMESH_BINARY_DIR) + "/usd_reader/read_usd.mjs";
  const std::string modules = std::string(SEMESH_BINARY_DIR) + "/usd_reader/node_modules/three";
  EXPECT_TRUE(boost::filesystem::exists(modules)) << "three.js is not installed in " << modules
                                                  << " (scripts/test.sh runs npm ci there from tests/usd_reader)";
  const auto r = runCommand("node " + reader + " " + file);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto brace = r.output.find("{\"meshes\"");
  return brace == std::string::npos ? nlohmann::json{} : nlohmann::json::parse(r.output.substr(brace));
}

}  // namespace

TEST(PlyExporter, Open3DReadsItAndOurReaderRoundTripsTheLabels) {
  const SemanticMesh mesh = twoClassSphere();
  ASSERT_GT(mesh.faces.size(), 500u);
  TempDir dir;
  exportWith("ply", "", mesh, dir.str());
  const std::string file = dir.file("mesh.ply");
  const nlohmann::json o3d = open3dRead(file);
  EXPECT_EQ(o3d.value("vertices", 0), static_cast<int>(mesh.vertices.size()));
  EXPECT_EQ(o3d.value("triangles", 0), static_cast<int>(mesh.faces.size()));
  EXPECT_TRUE(o3d.value("normals", false));
  EXPECT_TRUE(o3d.value("colors", false));
  const SemanticMesh back = readSemanticMeshPly(file);
  EXPECT_EQ(back.faces, mesh.faces);
  EXPECT_EQ(back.face_label, mesh.face_label);
  EXPECT_EQ(back.face_instance, mesh.face_instance);
  ASSERT_EQ(back.vertices.size(), mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_EQ(back.vertices[i].label, mesh.vertices[i].label);
    EXPECT_EQ(back.vertices[i].instance, mesh.vertices[i].instance);
    EXPECT_FLOAT_EQ(back.vertices[i].x, mesh.vertices[i].x);
  }
  // The header says binary little-endian.
  EXPECT_NE(test::readFile(file).find("format binary_little_endian 1.0"), std::string::npos);
}

TEST(ObjExporter, Open3DReadsItWithOneGroupAndMaterialPerClass) {
  const SemanticMesh mesh = twoClassSphere();
  TempDir dir;
  exportWith("obj", "", mesh, dir.str());
  const nlohmann::json o3d = open3dRead(dir.file("mesh.obj"));
  EXPECT_EQ(o3d.value("triangles", 0), static_cast<int>(mesh.faces.size()));
  EXPECT_GE(o3d.value("vertices", 0), static_cast<int>(mesh.vertices.size()));  // Open3D may split by normal/uv
  const std::string obj = test::readFile(dir.file("mesh.obj")), mtl = test::readFile(dir.file("mesh.mtl"));
  EXPECT_NE(obj.find("g chest_of_drawers\n"), std::string::npos);
  EXPECT_NE(obj.find("g S__ule__Marmor_\n"), std::string::npos);  // two bytes of UTF-8, a space, two parentheses
  EXPECT_NE(mtl.find("newmtl chest_of_drawers\n"), std::string::npos);
  exportWith("obj", "{group_by: instance, file: by_instance.obj}", mesh, dir.str());
  EXPECT_NE(test::readFile(dir.file("by_instance.obj")).find("g chest_of_drawers_11\n"), std::string::npos);
}

// The layer's arrays are formatted in chunks on the threads there are: one thread and two
// must give the same bytes, for a mesh whose parts span several chunks.
TEST(UsdExporter, OneThreadAndTwoWriteTheSameBytes) {
  const SemanticMesh mesh = twoClassSphere(0.01);
  ASSERT_GT(mesh.vertices.size(), 70000u);  // each half more than two chunks of 16384
  TempDir one, two;
  tbb::task_arena(1).execute([&] { exportWith("usd", "{usdz: true}", mesh, one.str()); });
  tbb::task_arena(2).execute([&] { exportWith("usd", "{usdz: true}", mesh, two.str()); });
  const std::string layer = test::readFile(one.file("mesh.usda"));
  EXPECT_GT(layer.size(), 4u << 20);
  EXPECT_TRUE(layer == test::readFile(two.file("mesh.usda")));
  EXPECT_TRUE(test::readFile(one.file("mesh.usdz")) == test::readFile(two.file("mesh.usdz")));
  // The arrays' chunks meet without a lost or doubled separator: one "(" per point tuple.
  const std::string opening = "point3f[] points = [";
  const std::size_t points_at = layer.find(opening);
  ASSERT_NE(points_at, std::string::npos);
  const std::size_t begin = points_at + opening.size();
  const std::string points = layer.substr(begin, layer.find(']', begin) - begin);
  EXPECT_GT(std::count(points.begin(), points.end(), '('), 2 * 16384);  // the first object spans chunks
  EXPECT_EQ(points.find(", , "), std::string::npos);
  EXPECT_EQ(points.find(")("), std::string::npos);
}

TEST(UsdExporter, ThreeJsLoadsOneMeshPerObjectUnderItsClass) {
  const SemanticMesh mesh = twoClassSphere();
  TempDir dir;
  exportWith("usd", "{usdz: true}", mesh, dir.str());
  const std::vector<MeshPart> parts = splitMeshParts(mesh, true);
  ASSERT_EQ(parts.size(), 2u);
  for (const std::string& file : {dir.file("mesh.usda"), dir.file("mesh.usdz")}) {
    SCOPED_TRACE(file);
    const nlohmann::json got = threeRead(file);
    ASSERT_TRUE(got.contains("meshes"));
    ASSERT_EQ(got["meshes"].size(), parts.size());
    std::size_t faces = 0;
    for (const auto& m : got["meshes"]) {
      faces += m["faces"].get<std::size_t>();
      EXPECT_EQ(m["grandparent"], "Semantics");
      EXPECT_TRUE(m["has_normals"].get<bool>());
    }
    EXPECT_EQ(faces, mesh.faces.size());
    EXPECT_EQ(got["meshes"][0]["parent"], "chest_of_drawers");
    EXPECT_EQ(got["meshes"][0]["name"], "chest_of_drawers_1");
    EXPECT_EQ(got["meshes"][0]["faces"].get<std::size_t>(), parts[0].faces.size());
    EXPECT_EQ(got["meshes"][1]["parent"], "S__ule__Marmor_");
    EXPECT_EQ(got["meshes"][1]["faces"].get<std::size_t>(), parts[1].faces.size());
  }
  const std::string text = test::readFile(dir.file("mesh.usda"));
  EXPECT_NE(text.find("metersPerUnit = 1"), std::string::npos);
  EXPECT_NE(text.find("upAxis = \"Z\""), std::string::npos);
  EXPECT_NE(text.find("string className = \"S\xC3\xA4ule (Marmor)\""), std::string::npos);  // the original name is kept
  EXPECT_NE(text.find("string semantics:class = \"chest of drawers\""), std::string::npos);
  // USDZ: the layer's data starts on a 64-byte boundary.
  const std::string z = test::readFile(dir.file("mesh.usdz"));
  ASSERT_GT(z.size(), 30u);
  const auto u16 = [&](std::size_t at) { return static_cast<std::size_t>(static_cast<unsigned char>(z[at]) | static_cast<unsigned char>(z[at + 1]) << 8); };
  EXPECT_EQ((30 + u16(26) + u16(28)) % 64, 0u);
  EXPECT_EQ(z.substr(30 + u16(26) + u16(28), 10), "#usda 1.0\n");
  // The stored layer is the .usda byte for byte, under the CRC-32 zip readers check
  // (Boost's, independent of the writer's zlib).
  const auto u32 = [&](std::size_t at) { return u16(at) | u16(at + 2) << 16; };
  EXPECT_EQ(u32(18), text.size());
  EXPECT_EQ(z.substr(30 + u16(26) + u16(28), text.size()), text);
  boost::crc_32_type crc;
  crc.process_bytes(text.data(), text.size());
  EXPECT_EQ(u32(14), crc.checksum());
}

namespace {

/// A strip of `n` triangles with one class and instance each, appended to `m`.
void addStrip(SemanticMesh& m, std::size_t n, std::uint16_t label, std::uint32_t instance, float y) {
  for (std::size_t k = 0; k < n; ++k) {
    const auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (int c = 0; c < 3; ++c) {
      MeshVertex v{};
      v.x = static_cast<float>(k) * 0.1f + (c == 1 ? 0.1f : 0.0f);
      v.y = y + (c == 2 ? 0.1f : 0.0f);
      v.z = 0;
      v.normal_z = 1;
      v.label = label;
      v.instance = instance;
      m.vertices.push_back(v);
    }
    m.faces.push_back({{base, base + 1, base + 2}});
    m.face_label.push_back(label);
    m.face_instance.push_back(instance);
  }
}

}  // namespace

TEST(UsdExporter, StuffIsOneMeshSpecksJoinTheRemainderAndNoUsdzUnlessAsked) {
  // ade20k: 0 wall (stuff), 69 bench (thing). The wall's faces carry three instances (a map
  // made with stuff_instances: true); bench 7 and 9 are objects, bench 8 a speck of 5 faces.
  SemanticMesh mesh;
  addStrip(mesh, 30, 0, 1, 0.0f);
  addStrip(mesh, 30, 0, 2, 1.0f);
  addStrip(mesh, 30, 0, 0, 2.0f);
  addStrip(mesh, 40, 69, 7, 3.0f);
  addStrip(mesh, 5, 69, 8, 4.0f);
  addStrip(mesh, 25, 69, 9, 5.0f);
  addStrip(mesh, 3, 69, 0, 6.0f);
  TempDir dir;
  exportWith("usd", "", mesh, dir.str());
  EXPECT_FALSE(boost::filesystem::exists(dir.file("mesh.usdz")));
  const nlohmann::json got = threeRead(dir.file("mesh.usda"));
  ASSERT_EQ(got["meshes"].size(), 4u) << got.dump();
  std::map<std::string, std::size_t> faces;
  for (const auto& m : got["meshes"]) faces[m["parent"].get<std::string>() + "/" + m["name"].get<std::string>()] = m["faces"].get<std::size_t>();
  EXPECT_EQ(faces["wall/wall"], 90u);
  EXPECT_EQ(faces["bench/bench_1"], 40u);
  EXPECT_EQ(faces["bench/bench_2"], 25u);
  EXPECT_EQ(faces["bench/remainder"], 8u);  // the speck and the faces in no object
  const std::string text = test::readFile(dir.file("mesh.usda"));
  EXPECT_NE(text.find("int semantics:instanceId = 9"), std::string::npos);  // the map's id stays
  // min_object_faces: 0 keeps every instance as its own mesh.
  exportWith("usd", "{min_object_faces: 0, file: all.usda}", mesh, dir.str());
  EXPECT_EQ(threeRead(dir.file("all.usda"))["meshes"].size(), 5u);
}

TEST(Exporters, AnEmptyMeshGivesValidEmptyFiles) {
  const SemanticMesh empty;
  TempDir dir;
  for (const char* plugin : {"ply", "obj", "usd"}) exportWith(plugin, "", empty, dir.str());
  EXPECT_EQ(open3dRead(dir.file("mesh.ply")).value("triangles", -1), 0);
  EXPECT_EQ(threeRead(dir.file("mesh.usda"))["meshes"].size(), 0u);
  EXPECT_EQ(readSemanticMeshPly(dir.file("mesh.ply")).faces.size(), 0u);
}

TEST(Exporters, AnUnwritableOutputFailsBeforeTheRunNamingThePath) {
  TempDir dir;
  test::writeFile(dir.file("a_file"), "not a folder");
  for (const char* plugin : {"ply", "obj", "usd"}) {
    auto e = test::makeStage<Exporter>(StageKind::Exporter, plugin, "", Calibration{}, awkwardClasses());
    try {
      e->prepare(dir.file("a_file") + "/out");
      ADD_FAILURE() << plugin << ": no error";
    } catch (const DataError& err) {
      EXPECT_NE(std::string(err.what()).find(dir.file("a_file")), std::string::npos) << err.what();
    }
  }
}

TEST(MeshExport, IdentifiersAreValidAndUnique) {
  EXPECT_EQ(sanitizeIdentifier("chest of drawers"), "chest_of_drawers");
  EXPECT_EQ(sanitizeIdentifier("3d-thing"), "_3d_thing");
  EXPECT_EQ(sanitizeIdentifier(""), "_");
  const auto ids = uniqueIdentifiers({"a b", "a-b", "a b"});
  EXPECT_EQ(ids.at("a b"), "a_b");
  EXPECT_EQ(ids.at("a-b"), "a_b_2");
}

TEST(Exporters, ARelativeOutputFolderKeepsEveryFileInIt) {
  // The USDZ and MTL paths derive from the main file's: with a relative folder they must
  // not land in folder/folder/.
  const SemanticMesh mesh = twoClassSphere();
  const std::string rel = "semesh_relative_export_test";
  boost::filesystem::remove_all(rel);
  exportWith("usd", "{usdz: true}", mesh, rel);
  exportWith("obj", "", mesh, rel);
  EXPECT_TRUE(boost::filesystem::exists(rel + "/mesh.usdz"));
  EXPECT_TRUE(boost::filesystem::exists(rel + "/mesh.mtl"));
  EXPECT_FALSE(boost::filesystem::exists(rel + "/" + rel));
  boost::filesystem::remove_all(rel);
}
