// `semesh remesh MAP.smap`: mesh and export a saved map again (other mesher parameters,
// other colourings, other exporters) without its recording.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>

#include <boost/filesystem.hpp>

#include "commands.hpp"
#include "semesh/errors.hpp"
#include "semesh/map_io.hpp"
#include "semesh/pipeline.hpp"

namespace semesh::cli {

namespace {

namespace fs = boost::filesystem;

const char* kRemeshUsage =
    "usage: semesh remesh MAP.smap [--pipeline P.yaml] [--set stage.key=value]... [--out DIR]\n"
    "  meshes a map saved by `semesh run --save-map` and exports the mesh, without the\n"
    "  recording. The mesher and exporters come from P.yaml (its other stages are ignored);\n"
    "  without it: marching_cubes and the ply + usd exporters with their defaults, and the\n"
    "  class table the map was made with. Examples:\n"
    "    semesh remesh out/map.smap --set mesher.min_weight=3 --out remeshed/\n"
    "    semesh remesh out/map.smap --set exporters.ply.colour=s_geom\n"
    "  --out DIR  (default remesh_out) gets the mesh files, remesh_pipeline.yaml when no\n"
    "             --pipeline was given, and report.json\n";

}  // namespace

int cmdRemesh(const Args& args) {
  std::string map_file, pipeline, out_dir = "remesh_out";
  std::vector<std::string> overrides;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) {
        SourceLocation where;
        where.file = "command line";
        throw ConfigError(where, "semesh remesh: " + a + " needs a value");
      }
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kRemeshUsage, stdout);
      return kOk;
    } else if (a == "--pipeline") {
      pipeline = value();
    } else if (a == "--set") {
      overrides.push_back(value());
    } else if (a == "--out") {
      out_dir = value();
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "semesh remesh: unknown option '%s'\n%s", a.c_str(), kRemeshUsage);
      return kUsage;
    } else if (map_file.empty()) {
      map_file = a;
    } else {
      std::fprintf(stderr, "semesh remesh: unexpected argument '%s'\n%s", a.c_str(), kRemeshUsage);
      return kUsage;
    }
  }
  if (map_file.empty()) {
    std::fputs(kRemeshUsage, stderr);
    return kUsage;
  }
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
  const PipelineConfig cfg = loadPipelineConfig(pipeline, overrides);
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
  std::ofstream((fs::path(out_dir) / "report.json").string()) << std::setw(2) << report.toJson() << "\n";
  std::printf("%s: %llu blocks (%.3f m voxels, %llu scans) -> %zu triangles in %.2f s; wrote %s\n", map_file.c_str(),
              static_cast<unsigned long long>(info.blocks), info.voxel_size, static_cast<unsigned long long>(info.scans), mesh.faces.size(),
              mesh_s, out_dir.c_str());
  return kOk;
}

}  // namespace semesh::cli
