// Exporter `ply`: the mesh as binary little-endian PLY with semesh's per-vertex and
// per-face properties (what MeshLab, CloudCompare, Blender and Open3D read).
#include <algorithm>
#include <cmath>

#include "semesh/class_table.hpp"
#include "semesh/util/colour_maps.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class PlyExporter : public Exporter {
 public:
  explicit PlyExporter(const StageInit& init)
      : file_(init.params.getString("file")),
        colour_(init.params.getString("colour")),
        tau_sem_(init.params.getDouble("tau_sem")),
        tau_geom_(init.params.getDouble("tau_geom")) {}

  void prepare(const std::string& out_dir) override { path_ = prepareOutputFile(out_dir, file_); }

  void write(const ExportInput& in) override {
    if (path_.empty()) prepare(in.out_dir);
    if (!in.mesh) {
      if (report_) report_->warnOnce("ply.no_mesher", "exporter 'ply': the pipeline has no mesher, nothing to write");
      return;
    }
    if (in.mesh->empty() && report_)
      report_->warnOnce("ply.empty", "the mesh is empty (no surface was observed): " + path_ + " is a valid PLY with no faces");
    if (colour_ == "class") {
      writeSemanticMeshPly(path_, *in.mesh);
    } else {
      SemanticMesh recoloured = *in.mesh;
      for (MeshVertex& v : recoloured.vertices) {
        const auto c = colourOf(v);
        v.r = c[0];
        v.g = c[1];
        v.b = c[2];
      }
      writeSemanticMeshPly(path_, recoloured);
    }
    if (report_) report_->set("exported.ply", path_);
  }

 private:
  Rgb colourOf(const MeshVertex& v) const {
    if (colour_ == "instance") return v.instance ? distinctColour(v.instance) : kNoValueGrey;
    if (colour_ == "s_sem") return scalarRamp(v.s_sem);
    if (colour_ == "s_geom") return scalarRamp(v.s_geom);
    return categoryColour(categoryOf(v.s_sem, v.s_geom, tau_sem_, tau_geom_));
  }

  std::string file_, colour_, path_;
  double tau_sem_ = 0.5, tau_geom_ = 0.5;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::text("file", "mesh.ply", "output file, relative to the run's output folder"),
          ParamSpec::text("colour", "class",
                          "vertex colours: class (class table colours), instance, s_sem or s_geom (blue 0 -> red 1), or category "
                          "(certain grey, semantic only blue, geometric only orange, both red)")
              .oneOf({"class", "instance", "s_sem", "s_geom", "category"}),
          ParamSpec::real("tau_sem", 0.5, "colour: category: the semantic flag threshold").range(0, 1),
          ParamSpec::real("tau_geom", 0.5, "colour: category: the geometric flag threshold").range(0, 1)};
}

}  // namespace

SEMESH_PLUGIN(PlyExporter, "ply", semesh::StageKind::Exporter,
              "binary PLY with per-vertex normals, colours, label, instance, s_sem, s_geom and per-face label, instance", schema)
