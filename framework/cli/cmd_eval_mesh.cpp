// `semesh eval mesh`: accuracy, completeness and F1 of a mesh against a ground truth.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "bench_support.hpp"
#include "commands.hpp"
#include "eval_pictures.hpp"
#include "mesh_metrics.hpp"
#include "uncertainty_metrics.hpp"
#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"
#include "semesh/ply.hpp"

namespace semesh::cli {

namespace fs = boost::filesystem;

namespace {

const char* kEvalMeshUsage =
    "usage: semesh eval mesh --mesh M.ply --gt G.ply|G.pcd [options]\n"
    "  samples the mesh by area, finds nearest neighbours both ways, drops distances over\n"
    "  D_max, and reports accuracy / completeness (inlier RMSE and %) and F1 per threshold,\n"
    "  per ground-truth class, and the share of mesh labels that match the ground truth's\n"
    "  --samples N          mesh samples (default 500000; a ground-truth mesh gets as many)\n"
    "  --seed N             sampling seed (default 1)\n"
    "  --dmax D             outlier radius D_max [m] (default 1.0)\n"
    "  --tau T              the headline threshold [m] (default 0.30)\n"
    "  --thresholds LIST    thresholds [m] (default 0.03,0.05,0.10,0.20,0.30)\n"
    "  --distance MODE      points (default: to the other side's nearest sample, the paper's way) or\n"
    "                       surface (to its nearest triangle; needs a ground-truth mesh; no floor\n"
    "                       from the sampling density, see docs/evaluation.md)\n"
    "  --gt-voxel V         downsample the ground truth to one point per V-metre voxel\n"
    "  --crop               drop mesh samples outside the ground truth's box (+ --crop-margin M, default 0.5)\n"
    "  --observed-voxel V   drop mesh samples whose V-metre voxel and neighbours hold no ground truth\n"
    "  --align FILE         initial 4x4 (16 numbers, row-major; or eval traj's JSON: T_gt_est)\n"
    "  --icp                refine the alignment with ICP (PCL; --icp-max-dist D, default 0.5)\n"
    "  --classes SPEC       class table for names (default ade20k)\n"
    "  --json OUT  --md OUT write the metrics as JSON / a Markdown table\n"
    "  --error-ply PREFIX   PREFIX_accuracy.ply and PREFIX_completeness.ply, coloured by distance\n"
    "  --samples-out DIR    the evaluated samples (reconstruction.ply, ground_truth.ply)\n"
    "  --pictures PREFIX    PREFIX_mesh.png (by class), PREFIX_accuracy.png and PREFIX_completeness.png\n"
    "                       (distances, 0 .. tau), linked from --md; off screen (Xvfb when no display)\n"
    "  --pictures-camera P  top, iso (default) or fit\n";

Eigen::Matrix4d readAlignment(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, "cannot be opened");
  std::stringstream ss;
  ss << in.rdbuf();
  std::vector<double> v;
  const std::string text = ss.str();
  if (text.find('{') != std::string::npos) {
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded()) throw DataError(path, "is not valid JSON");
    for (const char* key : {"T_gt_est", "alignment"})
      if (j.contains(key)) v = j[key].get<std::vector<double>>();
  } else {
    double x;
    std::stringstream nums(text);
    while (nums >> x) v.push_back(x);
  }
  if (v.size() != 16) throw DataError(path, "needs 16 numbers (a row-major 4x4), found " + std::to_string(v.size()));
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
  return T;
}

void writeSamples(const std::string& path, const std::vector<eval::SamplePoint>& pts) {
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.element("vertex", pts.size());
  for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
  w.property(T::UShort, "label");
  w.beginData();
  for (const auto& s : pts) {
    for (int k = 0; k < 3; ++k) w.put(s.p[k]);
    w.put(s.label);
  }
  w.close();
}

}  // namespace

int evalMesh(const Args& args) {
  std::string mesh_path, gt_path, json, md, error_prefix, samples_out, pictures, pictures_camera = "iso", classes = "ade20k";
  eval::MeshEvalOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("semesh eval mesh: " + a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kEvalMeshUsage, stdout);
      return kOk;
    } else if (a == "--mesh") mesh_path = value();
    else if (a == "--gt") gt_path = value();
    else if (a == "--samples") o.samples = static_cast<std::size_t>(std::stoul(value()));
    else if (a == "--seed") o.seed = std::stoull(value());
    else if (a == "--dmax") o.d_max = std::stod(value());
    else if (a == "--tau") o.tau = std::stod(value());
    else if (a == "--thresholds") {
      o.thresholds.clear();
      for (const std::string& t : splitList(value())) o.thresholds.push_back(std::stod(t));
    } else if (a == "--gt-voxel") o.gt_voxel = std::stod(value());
    else if (a == "--distance") o.distance = eval::distanceModeFromString(value());
    else if (a == "--crop") o.crop_to_gt_box = true;
    else if (a == "--crop-margin") o.crop_margin = std::stod(value());
    else if (a == "--observed-voxel") o.observed_voxel = std::stod(value());
    else if (a == "--align") o.initial = readAlignment(value());
    else if (a == "--icp") o.icp = true;
    else if (a == "--icp-max-dist") o.icp_max_correspondence = std::stod(value());
    else if (a == "--classes") classes = value();
    else if (a == "--json") json = value();
    else if (a == "--md") md = value();
    else if (a == "--error-ply") error_prefix = value();
    else if (a == "--samples-out") samples_out = value();
    else if (a == "--pictures") pictures = value();
    else if (a == "--pictures-camera") pictures_camera = value();
    else {
      std::fprintf(stderr, "semesh eval mesh: unexpected '%s'\n%s", a.c_str(), kEvalMeshUsage);
      return kUsage;
    }
  }
  if (mesh_path.empty() || gt_path.empty()) {
    std::fputs(kEvalMeshUsage, stderr);
    return kUsage;
  }
  if (!(o.d_max > 0) || !(o.tau > 0) || o.samples == 0) throw std::invalid_argument("--dmax, --tau and --samples must be positive");
  const ClassTable table = ClassTable::fromSpec(classes);
  std::map<std::uint16_t, std::string> names;
  for (const ClassInfo& c : table.all()) names[c.id] = c.name;
  const SemanticMesh mesh = readSemanticMeshPly(mesh_path);
  std::optional<SemanticMesh> gt_mesh;
  if (o.distance == eval::DistanceMode::Surface) {
    gt_mesh = eval::loadGroundTruthMesh(gt_path);
    if (!gt_mesh) throw DataError(gt_path, "--distance surface needs the ground truth as a mesh (a PLY with faces)");
  }
  const eval::MeshEvalResult r = evaluateMesh(mesh, eval::loadGroundTruth(gt_path, o.samples, o.seed), o, gt_mesh ? &*gt_mesh : nullptr);
  if (r.gt_faces_skipped || r.reconstruction_faces_skipped)
    std::fprintf(stderr, "semesh eval mesh: warning: left out %zu ground-truth and %zu reconstruction triangles with a non-finite corner\n",
                 r.gt_faces_skipped, r.reconstruction_faces_skipped);
  const std::string table_md = r.markdown(names);
  std::printf("%zu reconstruction samples, %zu ground-truth points, D_max %.2f m, distances to the nearest %s\n\n%s", r.reconstruction_points,
              r.gt_points, o.d_max, o.distance == eval::DistanceMode::Surface ? "triangle" : "sample", table_md.c_str());
  if (!json.empty()) {
    std::ofstream out(json);
    out << r.toJson(names).dump(2) << "\n";
    if (!out) throw DataError(json, "cannot write");
  }
  std::vector<std::string> picture_files;
  if (!pictures.empty()) picture_files = writeEvalPictures(mesh, r, o.tau, table, pictures, pictures_camera);
  if (!md.empty()) {
    std::ofstream out(md);
    out << "# Mesh evaluation\n\n`" << mesh_path << "` against `" << gt_path << "`\n\n" << table_md;
    const fs::path md_dir = fs::absolute(md).parent_path();
    for (const std::string& f : picture_files)
      out << "\n![" << fs::path(f).stem().string() << "](" << fs::absolute(f).lexically_relative(md_dir).string() << ")\n";
    if (!out) throw DataError(md, "cannot write");
  }
  if (!error_prefix.empty()) {
    eval::writeErrorPly(error_prefix + "_accuracy.ply", r.rec, r.d_rec, o.tau);
    eval::writeErrorPly(error_prefix + "_completeness.ply", r.gt, r.d_gt, o.tau);
  }
  if (!samples_out.empty()) {
    boost::filesystem::create_directories(samples_out);
    writeSamples(samples_out + "/reconstruction.ply", r.rec);
    writeSamples(samples_out + "/ground_truth.ply", r.gt);
  }
  return kOk;
}

int evalUncertainty(const Args& args) {
  std::string mesh_path, gt_path, json, md;
  eval::UncertaintyEvalOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("semesh eval uncertainty: " + a + " needs a value");
      return args[++i];
    };
    if (a == "--mesh") mesh_path = value();
    else if (a == "--gt-mesh") gt_path = value();
    else if (a == "--radius") o.radius = std::stod(value());
    else if (a == "--tau-sem") o.tau_sem = std::stod(value());
    else if (a == "--tau-geom") o.tau_geom = std::stod(value());
    else if (a == "--top") o.top_share = std::stod(value());
    else if (a == "--crease-deg") o.crease_deg = std::stod(value());
    else if (a == "--json") json = value();
    else if (a == "--md") md = value();
    else {
      std::fprintf(stderr,
                   "usage: semesh eval uncertainty --mesh M.ply --gt-mesh G.ply [--radius 0.2] [--tau-sem 0.5] [--tau-geom 0.5]\n"
                   "         [--top 0.05] [--crease-deg 30] [--json OUT] [--md OUT]\n"
                   "  where the mesh's uncertainty lands: the share of flagged (and of the top-scored) vertices within\n"
                   "  --radius of ground-truth creases / open edges and class boundaries, against the share of all vertices\n");
      return a == "--help" || a == "-h" ? kOk : kUsage;
    }
  }
  if (mesh_path.empty() || gt_path.empty()) throw std::invalid_argument("semesh eval uncertainty needs --mesh and --gt-mesh");
  eval::FeatureEdges edges;
  const auto rows = eval::evaluateFlagLocations(readSemanticMeshPly(mesh_path), readSemanticMeshPly(gt_path), o, &edges);
  const std::string table = eval::toMarkdown(rows);
  std::printf("ground truth: %zu crease, %zu open and %zu class edges; near = within %.2f m\n\n%s", edges.creases, edges.open_edges,
              edges.class_edges, o.radius, table.c_str());
  if (!json.empty()) {
    std::ofstream out(json);
    out << eval::toJson(rows, edges, o).dump(2) << "\n";
    if (!out) throw DataError(json, "cannot write");
  }
  if (!md.empty()) {
    std::ofstream out(md);
    out << table;
    if (!out) throw DataError(md, "cannot write");
  }
  return kOk;
}

}  // namespace semesh::cli
