// Exporter `obj`: Wavefront OBJ + MTL, one group and one material per class (or per
// instance), for tools that pick objects by group (Blender, MeshLab, game engines).
#include <cstdio>
#include <fstream>

#include <boost/filesystem.hpp>

#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/plugin.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/colour_maps.hpp"

namespace {

using namespace semesh;

class ObjExporter : public Exporter {
 public:
  explicit ObjExporter(const StageInit& init)
      : classes_(init.classes), file_(init.params.getString("file")), by_instance_(init.params.getString("group_by") == "instance") {}

  void prepare(const std::string& out_dir) override {
    path_ = prepareOutputFile(out_dir, file_);
    mtl_path_ = prepareOutputFile(out_dir, boost::filesystem::path(path_).replace_extension(".mtl").string());
  }

  void write(const ExportInput& in) override {
    if (path_.empty()) prepare(in.out_dir);
    if (!in.mesh) {
      if (report_) report_->warnOnce("obj.no_mesher", "exporter 'obj': the pipeline has no mesher, nothing to write");
      return;
    }
    const SemanticMesh& m = *in.mesh;
    if (m.empty() && report_) report_->warnOnce("obj.empty", "the mesh is empty (no surface was observed): " + path_ + " has no faces");
    const std::vector<MeshPart> parts = splitMeshParts(m, by_instance_);
    std::vector<std::string> names;
    for (const MeshPart& p : parts) names.push_back(partName(p));
    const auto ids = uniqueIdentifiers(names);
    AtomicFile mtl_file(mtl_path_, false), obj_file(path_, false);
    std::ostream& mtl = mtl_file.stream();
    mtl << "# semesh materials: one per " << (by_instance_ ? "instance" : "class") << "\n";
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const auto c = colourOf(parts[i]);
      mtl << "newmtl " << ids.at(names[i]) << "\n";
      char kd[96];
      std::snprintf(kd, sizeof kd, "Kd %.4f %.4f %.4f\n", c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
      mtl << kd << "Ka 0 0 0\nKs 0 0 0\nd 1\nillum 1\n\n";
    }
    std::ostream& obj = obj_file.stream();
    obj << "# semesh mesh: " << m.vertices.size() << " vertices, " << m.faces.size() << " faces\n";
    obj << "mtllib " << boost::filesystem::path(mtl_path_).filename().string() << "\n";
    char line[160];
    for (const MeshVertex& v : m.vertices) {
      // "v x y z r g b": the vertex-colour extension MeshLab, Blender and Open3D read.
      std::snprintf(line, sizeof line, "v %.6f %.6f %.6f %.4f %.4f %.4f\n", v.x, v.y, v.z, v.r / 255.0, v.g / 255.0, v.b / 255.0);
      obj << line;
    }
    for (const MeshVertex& v : m.vertices) {
      std::snprintf(line, sizeof line, "vn %.5f %.5f %.5f\n", v.normal_x, v.normal_y, v.normal_z);
      obj << line;
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const std::string& id = ids.at(names[i]);
      obj << "g " << id << "\nusemtl " << id << "\n";
      for (const auto& f : parts[i].faces) {
        const std::uint32_t a = parts[i].vertices[f[0]] + 1, b = parts[i].vertices[f[1]] + 1, c = parts[i].vertices[f[2]] + 1;
        obj << "f " << a << "//" << a << " " << b << "//" << b << " " << c << "//" << c << "\n";
      }
    }
    // Both written before either replaces its predecessor: the OBJ names its MTL.
    mtl_file.commit();
    obj_file.commit();
    if (report_) report_->set("exported.obj", path_);
  }

 private:
  std::string partName(const MeshPart& p) const {
    const std::string cls = p.label == kNoLabel ? "unlabelled" : classes_.nameOf(p.label);
    return by_instance_ ? cls + "_" + std::to_string(p.instance) : cls;
  }
  std::array<std::uint8_t, 3> colourOf(const MeshPart& p) const {
    if (by_instance_ && p.instance) return distinctColour(p.instance);
    return p.label == kNoLabel ? kUnlabelledColour : classes_.colourOf(p.label);
  }

  const ClassTable& classes_;
  std::string file_, path_, mtl_path_;
  bool by_instance_ = false;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::text("file", "mesh.obj", "output file (the .mtl goes beside it), relative to the run's output folder"),
          ParamSpec::text("group_by", "class", "one group and material per class or per instance").oneOf({"class", "instance"})};
}

}  // namespace

SEMESH_PLUGIN(ObjExporter, "obj", semesh::StageKind::Exporter, "Wavefront OBJ + MTL, one group and material per class or instance",
              schema)
