// `semesh remesh MAP.smap`: mesh and export a saved map again (other mesher parameters,
// other colourings, other exporters) without its recording.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <iostream>
#include <memory>

#include <boost/filesystem.hpp>

#include "commands.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/errors.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/host/pipeline.hpp"

namespace semesh::cli {

namespace {

namespace fs = boost::filesystem;

struct RemeshArgs {
  std::string map_file, pipeline, out_dir = "remesh_out";
  std::vector<std::string> overrides;
};

int remesh(const RemeshArgs& r) {
  const auto& [map_file, given_pipeline, out_dir, overrides] = r;
  std::string pipeline = given_pipeline;
  const auto t0 = std::chrono::steady_clock::now();
  MapFileInfo info;
  SemanticMap map = loadMap(map_file, &info);
  fs::create_directories(out_dir);
  if (pipeline.empty()) {
    pipeline = (fs::path(out_dir) / "remesh_pipeline.yaml").string();
    std::ofstream f(pipeline);
    f << "# written by semesh remesh for " << fs::absolute(map_file).string() << "\n"
      << "name: remesh\nclasses: " << info.classes << "\nmesher: {plugin: marching_cubes}\n";
    if (!f) throw DataError(pipeline, "cannot be written");
  }
  PipelineConfig cfg = loadPipelineConfig(pipeline, overrides);
  cfg.map.voxel_size = map.voxelSize();  // the saved map's, whatever the pipeline says
  PluginRegistry registry;
  Pipeline p = buildStages(cfg, registry, out_dir, {StageKind::Mesher, StageKind::Exporter});
  if (!p.mesher) throw DataError(pipeline, "has no mesher stage to remesh with");
  RunReport report;
  for (auto& e : p.exporters) e->prepare(out_dir);
  p.mesher->start(report);
  for (auto& e : p.exporters) e->start(report);
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  const auto t_mesh = std::chrono::steady_clock::now();
  p.mesher->update(map, all);
  p.mesher->finish();  // meshes whatever update() left for later (update_every)
  const SemanticMesh& mesh = p.mesher->mesh();
  const double mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_mesh).count();
  ExportInput in;
  in.mesh = &mesh;
  in.map = &map;
  in.out_dir = out_dir;
  for (auto& e : p.exporters) e->write(in);
  for (auto& e : p.exporters) e->finish();
  report.set("map", {{"file", map_file}, {"blocks", info.blocks}, {"scans", info.scans}, {"voxel_size", info.voxel_size},
                     {"written_by", info.written_by}});
  report.set("pipeline_file", cfg.file);
  report.set("stages", p.description);
  report.set("mesh", {{"vertices", mesh.vertices.size()}, {"faces", mesh.faces.size()}});
  report.set("mesh_seconds", mesh_s);
  report.set("wall_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  {
    std::ostringstream text;
    text << std::setw(2) << report.toJson() << "\n";
    writeFileAtomically((fs::path(out_dir) / "report.json").string(), text.str());
  }
  std::printf("%s: %llu blocks (%.3f m voxels, %llu scans) -> %zu triangles in %.2f s; wrote %s\n", map_file.c_str(),
              static_cast<unsigned long long>(info.blocks), info.voxel_size, static_cast<unsigned long long>(info.scans), mesh.faces.size(),
              mesh_s, out_dir.c_str());
  return kOk;
}

}  // namespace

void addRemeshCommand(CLI::App& app, Action& action) {
  auto r = std::make_shared<RemeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "remesh",
      "mesh a map saved by `semesh run --save-map` and export the mesh, without the recording. The mesher and\n"
      "exporters come from --pipeline (its other stages are ignored); without it: marching_cubes and the ply + usd\n"
      "exporters with their defaults, and the class table the map was made with. Examples:\n"
      "  semesh remesh out/map.smap --set mesher.min_weight=3 --out remeshed/\n"
      "  semesh remesh out/map.smap --set exporters.ply.colour=s_geom");
  cmd->add_option("map", r->map_file, "the saved map")->required()->type_name("MAP.smap");
  cmd->add_option("--pipeline", r->pipeline, "the pipeline whose mesher and exporters to use")->type_name("P.yaml");
  addSetOption(*cmd, r->overrides, "override a mesher or exporter parameter (repeatable)");
  cmd->add_option("--out", r->out_dir, "gets the mesh files, remesh_pipeline.yaml when no --pipeline was given, and report.json")
      ->capture_default_str();
  cmd->callback([&action, r] { action = [r] { return remesh(*r); }; });
}

}  // namespace semesh::cli
