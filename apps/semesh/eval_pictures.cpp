#include "eval_pictures.hpp"

#include "semesh/viewer/panel_window.hpp"

namespace semesh::cli {

namespace {

view::ViewData errorCloud(const std::vector<eval::SamplePoint>& samples, const std::vector<float>& distances, const std::string& name) {
  view::ViewData d;
  d.source = name;
  d.points.reserve(samples.size());
  auto& dist = d.properties["distance"];
  for (std::size_t i = 0; i < samples.size() && i < distances.size(); ++i) {
    d.points.push_back(samples[i].p);
    dist.push_back(distances[i]);
  }
  return d;
}

}  // namespace

std::vector<std::string> writeEvalPictures(const SemanticMesh& mesh, const eval::MeshEvalResult& r, double tau, const ClassTable& classes,
                                           const std::string& prefix, const std::string& camera) {
  view::PanelOptions o;
  o.width = 1280;
  o.height = 960;
  o.camera = view::parseCameraPreset(camera);
  o.colour.classes = &classes;
  std::vector<std::string> files;
  o.colour.mode = "label";
  view::renderToPng({view::Panel{view::viewDataFromMesh(mesh, "mesh"), "mesh by class"}}, o, prefix + "_mesh.png");
  files.push_back(prefix + "_mesh.png");
  o.colour.mode = "error";
  o.colour.range = std::make_pair(0.0, tau);
  o.point_size = 1.5;
  view::renderToPng({view::Panel{errorCloud(r.rec, r.d_rec, "accuracy"), "accuracy: mesh samples, distance to the ground truth [m]"}}, o,
                    prefix + "_accuracy.png");
  files.push_back(prefix + "_accuracy.png");
  view::renderToPng({view::Panel{errorCloud(r.gt, r.d_gt, "completeness"), "completeness: ground truth, distance to the mesh [m]"}}, o,
                    prefix + "_completeness.png");
  files.push_back(prefix + "_completeness.png");
  return files;
}

}  // namespace semesh::cli
