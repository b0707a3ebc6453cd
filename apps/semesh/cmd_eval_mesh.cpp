// `semesh eval mesh`: accuracy, completeness and F1 of a mesh against a ground truth.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "semesh/bench/bench_support.hpp"
#include "commands.hpp"
#include "semesh/util/atomic_file.hpp"
#include "eval_pictures.hpp"
#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/eval/uncertainty_metrics.hpp"
#include "semesh/eval/panoptic_metrics.hpp"
#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::cli {

namespace fs = boost::filesystem;

namespace {

struct MeshArgs {
  std::string mesh_path, gt_path, json, md, error_prefix, samples_out, pictures, pictures_camera = "iso", classes = "ade20k";
  std::string align, distance = "points", thresholds, observed_gt;
  eval::MeshEvalOptions options;
};

struct PanopticArgs {
  std::string mesh_path, gt_path, align, json, md, samples_out, classes = "ade20k";
  double density = 400, max_distance = 0.1;
  std::uint64_t seed = 1;
  bool count_unreconstructed = false;
  eval::PanopticOptions options;
};

struct UncertaintyArgs {
  std::string mesh_path, gt_path, json, md;
  eval::UncertaintyEvalOptions options;
};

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

int evalMesh(const MeshArgs& m) {
  const auto& [mesh_path, gt_path, json, md, error_prefix, samples_out, pictures, pictures_camera, classes, align, distance, thresholds,
               observed_gt, options] = m;
  eval::MeshEvalOptions o = options;
  o.distance = eval::distanceModeFromString(distance);
  if (!align.empty()) o.initial = readAlignment(align);
  if (!thresholds.empty()) {
    o.thresholds.clear();
    for (const std::string& t : splitList(thresholds)) o.thresholds.push_back(std::stod(t));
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
  std::vector<eval::SamplePoint> observed;
  if (!observed_gt.empty()) {
    observed = eval::loadObservedPoints(observed_gt);
    o.observed_gt = &observed;
  }
  const eval::MeshEvalResult r = evaluateMesh(mesh, eval::loadGroundTruth(gt_path, o.samples, o.seed), o, gt_mesh ? &*gt_mesh : nullptr);
  if (r.gt_faces_skipped || r.reconstruction_faces_skipped)
    std::fprintf(stderr, "semesh eval mesh: warning: left out %zu ground-truth and %zu reconstruction triangles with a non-finite corner\n",
                 r.gt_faces_skipped, r.reconstruction_faces_skipped);
  // A mesh in the odometry's frame scored against a ground truth in its own frame scores
  // low without a word: say so when most of the mesh is far and no alignment was given.
  if (align.empty() && !o.icp && r.reconstruction_points && r.at_tau.acc_percent < 50)
    std::fprintf(stderr, "semesh eval mesh: warning: only %.1f %% of the mesh lies within %.2f m of the ground truth: are they in one "
                 "frame? A mesh in the odometry's frame needs --align (semesh eval traj --est OUT/trajectory.tum --gt GT_TRAJECTORY "
                 "--json T.json, then --align T.json)\n", r.at_tau.acc_percent, o.tau);
  const std::string table_md = r.markdown(names);
  std::string observed_note;
  if (o.observed_gt)
    observed_note = " (observed: within " + std::to_string(o.observed_radius).substr(0, 5) + " m of " + observed_gt + "; " +
                    std::to_string(r.gt_points_unobserved) + " unobserved left out)";
  std::printf("%zu reconstruction samples, %zu ground-truth points%s, D_max %.2f m, distances to the nearest %s\n\n%s", r.reconstruction_points,
              r.gt_points, observed_note.c_str(), o.d_max, o.distance == eval::DistanceMode::Surface ? "triangle" : "sample", table_md.c_str());
  if (!json.empty()) {
    writeFileAtomically(json, r.toJson(names).dump(2) + "\n");
  }
  std::vector<std::string> picture_files;
  if (!pictures.empty()) picture_files = writeEvalPictures(mesh, r, o.tau, table, pictures, pictures_camera);
  if (!md.empty()) {
    AtomicFile file(md, false);
    std::ostream& out = file.stream();
    out << "# Mesh evaluation\n\n`" << mesh_path << "` against `" << gt_path << "`" << observed_note << "\n\n" << table_md;
    const fs::path md_dir = fs::absolute(md).parent_path();
    for (const std::string& f : picture_files)
      out << "\n![" << fs::path(f).stem().string() << "](" << fs::absolute(f).lexically_relative(md_dir).string() << ")\n";
    file.commit();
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

int evalPanoptic(const PanopticArgs& a) {
  const ClassTable table = ClassTable::fromSpec(a.classes);
  const Eigen::Matrix4d T = a.align.empty() ? Eigen::Matrix4d::Identity() : readAlignment(a.align);
  const eval::LabelledSurfaceSamples rec = eval::sampleFaces(readSemanticMeshPly(a.mesh_path), a.density, a.seed);
  if (rec.points.empty()) throw DataError(a.mesh_path, "has no surface to evaluate");
  const eval::LabelledSurfaceSamples gt = eval::loadPanopticGroundTruth(a.gt_path, a.density, a.seed + 1);
  const std::vector<eval::PanopticSample> samples = eval::panopticSamples(rec, gt, T, a.max_distance, a.count_unreconstructed);
  const eval::PanopticResult r = eval::evaluatePanoptic(samples, table, a.options);
  const std::string md = r.markdown(table);
  std::printf("%zu samples (%.1f m^2 of mesh at %.0f per m^2): %zu on unlabelled faces (left out), %zu without a ground-truth class "
              "within %.2f m (void), %zu of the ground truth not reconstructed\n\n%s",
              r.samples, rec.area, a.density, r.pred_void, r.gt_void, a.max_distance, r.unreconstructed, md.c_str());
  if (a.align.empty() && r.samples && r.gt_void * 2 > r.samples)
    std::fprintf(stderr, "semesh eval panoptic: warning: most of the mesh is farther than %.2f m from the ground truth: a mesh in the "
                 "odometry's frame needs --align (eval traj's JSON)\n", a.max_distance);
  if (!a.json.empty()) {
    writeFileAtomically(a.json, r.toJson(table).dump(2) + "\n");
  }
  if (!a.md.empty()) {
    AtomicFile file(a.md, false);
    std::ostream& out = file.stream();
    out << "# Panoptic quality\n\n`" << a.mesh_path << "` against `" << a.gt_path << "`\n\n" << md;
    file.commit();
  }
  if (!a.samples_out.empty()) {
    AtomicFile file(a.samples_out, false);
    std::ostream& out = file.stream();
    out << "gt_class,gt_instance,pred_class,pred_instance,reconstructed\n";
    for (const eval::PanopticSample& s : samples)
      out << s.gt_class << ',' << s.gt_instance << ',' << s.pred_class << ',' << s.pred_instance << ',' << (s.reconstructed ? 1 : 0) << '\n';
    file.commit();
  }
  return kOk;
}

int evalUncertainty(const UncertaintyArgs& u) {
  const auto& [mesh_path, gt_path, json, md, o] = u;
  eval::FeatureEdges edges;
  const auto rows = eval::evaluateFlagLocations(readSemanticMeshPly(mesh_path), readSemanticMeshPly(gt_path), o, &edges);
  const std::string table = eval::toMarkdown(rows);
  std::printf("ground truth: %zu crease, %zu open and %zu class edges; near = within %.2f m\n\n%s", edges.creases, edges.open_edges,
              edges.class_edges, o.radius, table.c_str());
  if (!json.empty()) {
    writeFileAtomically(json, eval::toJson(rows, edges, o).dump(2) + "\n");
  }
  if (!md.empty()) {
    AtomicFile file(md, false);
    std::ostream& out = file.stream();
    out << table;
    file.commit();
  }
  return kOk;
}

}  // namespace

void addEvalMeshCommand(CLI::App& eval, Action& action) {
  auto m = std::make_shared<MeshArgs>();
  eval::MeshEvalOptions& o = m->options;
  CLI::App* cmd = eval.add_subcommand(
      "mesh",
      "mesh accuracy, completeness and F1 per threshold and ground-truth class: the mesh is sampled by area, nearest\n"
      "neighbours are found both ways, distances over D_max are dropped; also the share of mesh labels that match");
  cmd->add_option("--mesh", m->mesh_path, "the mesh (PLY)")->required();
  cmd->add_option("--gt", m->gt_path, "the ground truth: a mesh (PLY with faces) or points (PLY, PCD)")->required();
  cmd->add_option("--samples", o.samples, "mesh samples (a ground-truth mesh gets as many)")->check(wholeIn(1, 1e9))->capture_default_str();
  cmd->add_option("--seed", o.seed, "sampling seed")->check(wholeIn(0, 1e15))->capture_default_str();
  cmd->add_option("--dmax", o.d_max, "outlier radius D_max in metres")->check(finiteIn(1e-6, 1e6))->capture_default_str();
  cmd->add_option("--tau", o.tau, "the headline threshold in metres")->check(finiteIn(1e-6, 1e6))->capture_default_str();
  cmd->add_option("--thresholds", m->thresholds, "thresholds in metres (default 0.03,0.05,0.10,0.20,0.30)")
      ->check(finiteListIn(1e-6, 1e6))->type_name("LIST");
  cmd->add_option("--distance", m->distance,
                  "points: to the other side's nearest sample (the paper's way); surface: to its nearest triangle (needs a\n"
                  "ground-truth mesh; no floor from the sampling density, see docs/evaluation.md)")
      ->check(CLI::IsMember({"points", "surface"}))->capture_default_str();
  cmd->add_option("--gt-voxel", o.gt_voxel, "downsample the ground truth to one point per voxel of this size (0: off)")
      ->check(finiteIn(0, 1e3))->capture_default_str();
  cmd->add_flag("--crop", o.crop_to_gt_box, "drop mesh samples outside the ground truth's box (+ --crop-margin)");
  cmd->add_option("--crop-margin", o.crop_margin, "margin of --crop in metres")->check(finiteIn(0, 1e3))->capture_default_str();
  cmd->add_option("--observed-voxel", o.observed_voxel, "drop mesh samples whose voxel of this size and its neighbours hold no ground truth")
      ->check(finiteIn(0, 1e3))->capture_default_str();
  cmd->add_option("--observed-gt", m->observed_gt,
                  "completeness only of the ground truth near these points, the ones the sensor hit (the simulator's gt_observed.ply); "
                  "accuracy still measures to all of it")->type_name("FILE");
  cmd->add_option("--observed-radius", o.observed_radius, "near = within this many metres, for --observed-gt")
      ->check(finiteIn(1e-6, 1e3))->capture_default_str();
  cmd->add_option("--align", m->align, "initial 4x4 (16 numbers, row-major; or eval traj's JSON: T_gt_est)")->type_name("FILE");
  cmd->add_flag("--icp", o.icp, "refine the alignment with ICP (PCL)");
  cmd->add_option("--icp-max-dist", o.icp_max_correspondence, "ICP's correspondence distance in metres")
      ->check(finiteIn(1e-6, 1e3))->capture_default_str();
  cmd->add_option("--classes", m->classes, "class table for names")->capture_default_str();
  cmd->add_option("--json", m->json, "write the metrics as JSON");
  cmd->add_option("--md", m->md, "write the metrics as a Markdown table");
  cmd->add_option("--error-ply", m->error_prefix, "PREFIX_accuracy.ply and PREFIX_completeness.ply, coloured by distance")->type_name("PREFIX");
  cmd->add_option("--samples-out", m->samples_out, "the evaluated samples (reconstruction.ply, ground_truth.ply)")->type_name("DIR");
  cmd->add_option("--pictures", m->pictures,
                  "PREFIX_mesh.png (by class), PREFIX_accuracy.png and PREFIX_completeness.png (distances, 0 .. tau), linked\n"
                  "from --md; off screen (Xvfb when no display)")
      ->type_name("PREFIX");
  cmd->add_option("--pictures-camera", m->pictures_camera, "camera of --pictures")->check(CLI::IsMember({"top", "iso", "fit"}))->capture_default_str();
  cmd->callback([&action, m] { action = [m] { return evalMesh(*m); }; });
}

void addEvalUncertaintyCommand(CLI::App& eval, Action& action) {
  auto u = std::make_shared<UncertaintyArgs>();
  eval::UncertaintyEvalOptions& o = u->options;
  CLI::App* cmd = eval.add_subcommand(
      "uncertainty",
      "where the mesh's uncertainty lands: the share of flagged (and of the top-scored) vertices within --radius of\n"
      "ground-truth creases / open edges and class boundaries, against the share of all vertices");
  cmd->add_option("--mesh", u->mesh_path, "the mesh (PLY with s_sem / s_geom)")->required();
  cmd->add_option("--gt-mesh", u->gt_path, "the ground-truth mesh (PLY)")->required();
  cmd->add_option("--radius", o.radius, "near = within this many metres")->check(finiteIn(1e-6, 1e3))->capture_default_str();
  cmd->add_option("--tau-sem", o.tau_sem, "semantic flag threshold")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--tau-geom", o.tau_geom, "geometric flag threshold")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--top", o.top_share, "share of the top-scored vertices")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--crease-deg", o.crease_deg, "dihedral angle of a crease in degrees")->check(finiteIn(0, 180))->capture_default_str();
  cmd->add_option("--json", u->json, "write the rows as JSON");
  cmd->add_option("--md", u->md, "write the rows as a Markdown table");
  cmd->callback([&action, u] { action = [u] { return evalUncertainty(*u); }; });
}

void addEvalPanopticCommand(CLI::App& eval, Action& action) {
  auto a = std::make_shared<PanopticArgs>();
  CLI::App* cmd = eval.add_subcommand(
      "panoptic",
      "panoptic quality of a labelled mesh (Kirillov et al.): both surfaces sampled at one density, each mesh sample\n"
      "given the class and instance of its nearest ground-truth sample, each ground-truth sample far from the mesh\n"
      "counted as not reconstructed; PQ, SQ, RQ per class and averaged over things and stuff (stuff: one segment per\n"
      "class), whole objects and predicted instances per object (docs/evaluation.md)");
  cmd->add_option("--mesh", a->mesh_path, "the mesh (PLY with per-face label and instance)")->required();
  cmd->add_option("--gt", a->gt_path, "the ground truth: a mesh or points with label and instance (the simulator's gt_mesh.ply or gt_points.ply)")
      ->required();
  cmd->add_option("--align", a->align, "4x4 taking the mesh into the ground truth's frame (16 numbers, or eval traj's JSON: T_gt_est)")
      ->type_name("FILE");
  cmd->add_option("--density", a->density, "samples per m^2 on both sides (points given as ground truth are taken at this density)")
      ->check(finiteIn(1, 100000))->capture_default_str();
  cmd->add_option("--max-dist", a->max_distance, "a mesh sample farther than this from the ground truth is void [m]")
      ->check(finiteIn(1e-4, 10))->capture_default_str();
  cmd->add_option("--seed", a->seed, "sampling seed")->check(wholeIn(0, 1e15))->capture_default_str();
  cmd->add_flag("--count-unreconstructed", a->count_unreconstructed,
               "also count ground truth far from the mesh, as not reconstructed (for a ground truth of only what was seen)");
  cmd->add_option("--iou", a->options.match_iou, "a match needs more than this IoU")->check(finiteIn(0.5, 1))->capture_default_str();
  cmd->add_option("--classes", a->classes, "class table: names and which classes are things")->capture_default_str();
  cmd->add_option("--json", a->json, "write the metrics as JSON");
  cmd->add_option("--md", a->md, "write the metrics as Markdown tables");
  cmd->add_option("--samples-out", a->samples_out, "the evaluated samples as CSV (gt_class, gt_instance, pred_class, pred_instance, reconstructed)")
      ->type_name("CSV");
  cmd->callback([&action, a] { action = [a] { return evalPanoptic(*a); }; });
}

}  // namespace semesh::cli
