// Map persistence and determinism through the semesh command: the same recording and
// configuration give byte-identical files, with the stages overlapped or not; a saved map meshes again to the same mesh,
// continues integrating, and is saved when the memory budget stops a run.
#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semesh/host/map_io.hpp"
#include "sim_recording.hpp"

using namespace semesh;
using namespace semesh::test;
namespace fs = boost::filesystem;

namespace {

/// The demo pipeline (lio odometry, masks, the three filters, transfer, label-aware TSDF,
/// uncertainty, marching cubes) on the small recording, threads fixed at 2.
std::string demoRun(const std::string& out, const std::string& extra = "") {
  const auto& rec = smallRecording();
  return std::string("'") + SEMESH_CLI + "' run '" + SEMESH_SOURCE_DIR + "/configs/demo.yaml' --quiet --no-progress --out " + out +
         " --set source.path=" + rec.file("recording.bag") +
         " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
         " --set masks.path=" + rec.file("masks") + " --set calibration.camchain=" + rec.file("camchain.yaml") +
         " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml") + " --set integrator.threads=2 --set mesher.threads=2 " + extra;
}

std::string cli() { return std::string("'") + SEMESH_CLI + "' "; }

}  // namespace

TEST(Determinism, TheSameRunTwiceGivesByteIdenticalMeshesAndMaps) {
  TempDir d;
  for (const char* run : {"a", "b"}) {
    const auto r = runCommand(demoRun(d.file(run), std::string("--save-map ") + d.file(run) + "/map.smap"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const std::string a = readFile(d.file("a/mesh.ply")), b = readFile(d.file("b/mesh.ply"));
  ASSERT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b) << "mesh.ply differs between two identical runs";
  EXPECT_TRUE(readFile(d.file("a/mesh.usda")) == readFile(d.file("b/mesh.usda")));
  EXPECT_TRUE(readFile(d.file("a/map.smap")) == readFile(d.file("b/map.smap")));
  // Fusing on the map thread while the next scan is located (the default) changes nothing:
  // the same files as the serial run.
  const auto serial = runCommand(demoRun(d.file("serial"), "--set run.overlap_stages=false --save-map " + d.file("serial/map.smap")));
  ASSERT_EQ(serial.exit_code, 0) << serial.output;
  EXPECT_TRUE(readFile(d.file("serial/mesh.ply")) == a) << "mesh.ply differs between the overlapped and the serial run";
  EXPECT_TRUE(readFile(d.file("serial/mesh.usda")) == readFile(d.file("a/mesh.usda")));
  EXPECT_TRUE(readFile(d.file("serial/map.smap")) == readFile(d.file("a/map.smap")));
  EXPECT_TRUE(readFile(d.file("serial/trajectory.tum")) == readFile(d.file("a/trajectory.tum")));
  EXPECT_TRUE(readFile(d.file("a/trajectory.tum")) == readFile(d.file("b/trajectory.tum")));
  // And the labelled scans, every one (those of the scans after lio's initialisation).
  std::size_t scans = 0, serial_scans = 0;
  for (fs::directory_iterator it(d.file("a/labelled")), end; it != end; ++it, ++scans) {
    const std::string name = it->path().filename().string();
    EXPECT_TRUE(readFile(it->path().string()) == readFile(d.file("serial/labelled/" + name))) << name;
  }
  for (fs::directory_iterator it(d.file("serial/labelled")), end; it != end; ++it) ++serial_scans;
  EXPECT_GT(scans, 5u);
  EXPECT_EQ(scans, serial_scans);
}

TEST(MapPersistence, TheMeshCarriesTheFinalScoresWhenScoringAndMeshingKeepDifferentPeriods) {
  // Scores every 7 scans, meshes every 10 (and 4), through the pipeline: the scores of
  // the scans after the last scoring must reach the exported mesh (the scan processor
  // flushes them to the mesher before the stages finish). A saved map meshed again is
  // the full extraction to compare with. (Blocks rescored after the view left them:
  // UncertaintyStage.TheMeshCarriesTheFinalScoresWhicheverTheScoringAndMeshingPeriods.)
  TempDir d;
  for (const char* mesh_every : {"10", "4"}) {
    const std::string run = d.file(std::string("run") + mesh_every), again = d.file(std::string("re") + mesh_every);
    const auto r = runCommand(demoRun(run, "--save-map " + run + "/map.smap --set uncertainty.update_every=7 --set mesher.update_every=" + mesh_every));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto remesh = runCommand(cli() + "remesh " + run + "/map.smap --out " + again);
    ASSERT_EQ(remesh.exit_code, 0) << remesh.output;
    const std::string mesh = readFile(run + "/mesh.ply");
    ASSERT_GT(mesh.size(), 10000u);
    EXPECT_TRUE(mesh == readFile(again + "/mesh.ply")) << "meshing every " << mesh_every << " scans: the run's mesh is not its map's";
  }
}

TEST(MapPersistence, SaveRemeshContinueAndTheBudget) {
  TempDir d;
  const auto first = runCommand(demoRun(d.file("run"), "--save-map " + d.file("run/map.smap")));
  ASSERT_EQ(first.exit_code, 0) << first.output;
  MapFileInfo info;
  const SemanticMap map = loadMap(d.file("run/map.smap"), &info);
  EXPECT_GT(map.blockCount(), 50u);
  EXPECT_EQ(info.scans, nlohmann::json::parse(readFile(d.file("run/report.json")))["scans"].get<std::uint64_t>());

  // Meshing the saved map again gives the run's own mesh, byte for byte.
  const auto remesh = runCommand(cli() + "remesh " + d.file("run/map.smap") + " --out " + d.file("re"));
  ASSERT_EQ(remesh.exit_code, 0) << remesh.output;
  EXPECT_TRUE(readFile(d.file("run/mesh.ply")) == readFile(d.file("re/mesh.ply")));
  // ... and with other mesher parameters, another one.
  const auto strict = runCommand(cli() + "remesh " + d.file("run/map.smap") + " --out " + d.file("strict") +
                                 " --set mesher.min_weight=20 --set exporters.ply.colour=instance");
  ASSERT_EQ(strict.exit_code, 0) << strict.output;
  const auto faces = [&](const std::string& dir) {
    return nlohmann::json::parse(readFile(dir + "/report.json"))["mesh"]["faces"].get<std::size_t>();
  };
  EXPECT_LT(faces(d.file("strict")), faces(d.file("re")));

  // Continuing: the map is loaded, integrated into, and saved with the scans added up.
  const auto more = runCommand(demoRun(d.file("more"), "--load-map " + d.file("run/map.smap") + " --save-map " + d.file("more/map.smap")));
  ASSERT_EQ(more.exit_code, 0) << more.output;
  MapFileInfo more_info;
  const SemanticMap continued = loadMap(d.file("more/map.smap"), &more_info);
  EXPECT_EQ(more_info.scans, 2 * info.scans);
  EXPECT_GE(continued.blockCount(), map.blockCount());
  EXPECT_NE(readFile(d.file("more/report.json")).find("\"map_loaded\""), std::string::npos);
  const auto wrong = runCommand(demoRun(d.file("wrong"), "--load-map " + d.file("run/map.smap") + " --set map.voxel_size=0.2"));
  EXPECT_NE(wrong.exit_code, 0);
  EXPECT_NE(wrong.output.find("0.2"), std::string::npos) << wrong.output;
  EXPECT_NE(wrong.output.find("map.smap"), std::string::npos) << wrong.output;
  const auto missing = runCommand(demoRun(d.file("missing"), "--load-map " + d.file("nope.smap")));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("nope.smap"), std::string::npos) << missing.output;

  // The memory budget stops the run with a clear error; the map built so far is saved.
  // 90 % of what the whole recording needs: the first scans fit, a later one does not.
  const double budget_mb = 0.9 * static_cast<double>(map.blockCount() * map.bytesPerBlock()) / (1024 * 1024);
  const auto budget = runCommand(demoRun(d.file("budget"), "--set integrator.memory_budget_mb=" + std::to_string(budget_mb) + " --save-map " +
                                                            d.file("budget/map.smap")));
  EXPECT_EQ(budget.exit_code, 1) << budget.output;
  EXPECT_NE(budget.output.find("memory_budget_mb"), std::string::npos) << budget.output;
  const SemanticMap partial = loadMap(d.file("budget/map.smap"));
  EXPECT_GT(partial.blockCount(), 0u) << budget.output;

  EXPECT_LE(static_cast<double>(partial.blockCount() * partial.bytesPerBlock()), budget_mb * 1024 * 1024);
  EXPECT_TRUE(boost::filesystem::exists(d.file("budget/mesh.ply"))) << "what exists is exported too";
}

TEST(ClassAdaptiveResolution, BothLevelsAreSavedRemeshedAndIndependentOfThreadsAndOverlap) {
  TempDir d;
  const std::string fine = "--set integrator.fine_level=true --save-map ";
  const auto run = runCommand(demoRun(d.file("run"), fine + d.file("run/map.smap")));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  MapFileInfo info;
  const SemanticMap map = loadMap(d.file("run/map.smap"), &info);
  ASSERT_NE(map.fine(), nullptr);
  EXPECT_GT(info.fine_blocks, 0u) << "the small hall's railings and columns refine blocks";
  EXPECT_LT(info.fine_blocks, 8 * info.blocks / 2) << "most of the map stays coarse";
  // The saved levels mesh again to the run's mesh, byte for byte.
  const auto remesh = runCommand(cli() + "remesh " + d.file("run/map.smap") + " --out " + d.file("re"));
  ASSERT_EQ(remesh.exit_code, 0) << remesh.output;
  const std::string mesh = readFile(d.file("run/mesh.ply"));
  EXPECT_TRUE(mesh == readFile(d.file("re/mesh.ply")));
  // One thread instead of two, and the stages not overlapped: the same map and mesh.
  const auto one = runCommand(demoRun(d.file("one"), "--set integrator.threads=1 --set mesher.threads=1 --set run.overlap_stages=false " +
                                                         fine + d.file("one/map.smap")));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_TRUE(readFile(d.file("one/map.smap")) == readFile(d.file("run/map.smap")));
  EXPECT_TRUE(readFile(d.file("one/mesh.ply")) == mesh);
  // Without the finer level: another mesh (and a version-1 map).
  const auto coarse = runCommand(demoRun(d.file("coarse"), "--save-map " + d.file("coarse/map.smap")));
  ASSERT_EQ(coarse.exit_code, 0) << coarse.output;
  EXPECT_FALSE(readFile(d.file("coarse/mesh.ply")) == mesh);
  EXPECT_EQ(loadMap(d.file("coarse/map.smap")).fine(), nullptr);
}
