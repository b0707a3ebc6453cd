// Exporter `usd`: the mesh as a USD layer (.usda text, optionally packaged as .usdz), one
// UsdGeom.Mesh per object under /World/Semantics/<class>/ (a stuff class is one mesh), for
// USD viewers and engines (usdview, Omniverse, Blender, three.js).
#include <array>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <unordered_map>

#include <boost/filesystem.hpp>

#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/number_text.hpp"
#include "semesh/plugin.hpp"
#include "layer_text.hpp"
#include "usdz_package.hpp"

namespace {

/// printf's %.{precision}g of `v` appended to `out`.
void appendG(std::string& out, double v, int precision) { semesh::appendGeneral(out, v, precision); }

void appendInt(std::string& out, std::uint32_t v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// The text of each 8-bit colour channel as a display colour, c / 255 at %.4g: 256 values,
/// formatted once instead of three times per vertex.
const std::array<std::string, 256>& channelTexts() {
  static const std::array<std::string, 256> texts = [] {
    std::array<std::string, 256> t;
    for (int c = 0; c < 256; ++c) appendG(t[c], c / 255.0, 4);
    return t;
  }();
  return texts;
}

/// "(r, g, b)" of an 8-bit colour, preceded by ", " unless it is the array's first (k == 0).
void appendColour(std::string& out, std::size_t k, const std::array<std::uint8_t, 3>& c) {
  const auto& texts = channelTexts();
  out += k ? ", (" : "(";
  out += texts[c[0]];
  out += ", ";
  out += texts[c[1]];
  out += ", ";
  out += texts[c[2]];
  out += ')';
}

/// "(a, b, c)", preceded by ", " unless it is the array's first (k == 0).
void appendTuple(std::string& out, std::size_t k, double a, double b, double c, int precision) {
  out += k ? ", (" : "(";
  appendG(out, a, precision);
  out += ", ";
  appendG(out, b, precision);
  out += ", ";
  appendG(out, c, precision);
  out += ')';
}

using namespace semesh;

/// A USD string literal: quotes and backslashes escaped (UTF-8 is kept).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

class UsdExporter : public Exporter {
 public:
  explicit UsdExporter(const StageInit& init)
      : classes_(init.classes),
        file_(init.params.getString("file")),
        usdz_(init.params.getBool("usdz")),
        colour_(init.params.getString("colour")),
        min_object_faces_(static_cast<std::size_t>(init.params.getInt("min_object_faces"))) {}

  void prepare(const std::string& out_dir) override {
    path_ = prepareOutputFile(out_dir, file_);
    if (usdz_) usdz_path_ = prepareOutputFile(out_dir, boost::filesystem::path(path_).replace_extension(".usdz").string());
  }

  void write(const ExportInput& in) override {
    if (path_.empty()) prepare(in.out_dir);
    if (!in.mesh) {
      if (report_) report_->warnOnce("usd.no_mesher", "exporter 'usd': the pipeline has no mesher, nothing to write");
      return;
    }
    if (in.mesh->empty() && report_)
      report_->warnOnce("usd.empty", "the mesh is empty (no surface was observed): " + path_ + " has no meshes");
    const std::vector<MeshPart> parts = objectParts(*in.mesh);
    const usd::LayerText text = layer(*in.mesh, parts);
    AtomicFile f(path_);
    text.writeTo(f.stream());
    f.commit();
    if (usdz_) usd::writeUsdz(usdz_path_, {{boost::filesystem::path(path_).filename().string(), text.joined()}});
    if (report_) report_->set("exported.usd", path_);
  }

 private:
  std::string className(std::uint16_t label) const { return label == kNoLabel ? "unlabelled" : classes_.nameOf(label); }

  /// One part per object: a stuff class's faces are one part whatever instances they carry,
  /// and a thing instance of fewer than min_object_faces faces joins its class's remainder
  /// (instance 0), so that a person browsing the scene sees objects, not specks.
  std::vector<MeshPart> objectParts(const SemanticMesh& m) const {
    std::vector<std::uint32_t> instances = m.face_instance;
    instances.resize(m.faces.size(), 0);
    // Faces per (label, instance); a hash table, as a million faces pass through it.
    std::unordered_map<std::uint64_t, std::size_t> faces_of;
    auto key = [&](std::size_t f) {
      const std::uint16_t label = f < m.face_label.size() ? m.face_label[f] : kNoLabel;
      return std::uint64_t{label} << 32 | instances[f];
    };
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const std::uint16_t label = f < m.face_label.size() ? m.face_label[f] : kNoLabel;
      const ClassInfo* info = label == kNoLabel ? nullptr : classes_.find(label);
      if (!info || !info->is_thing) instances[f] = 0;  // stuff, unlabelled, or outside the table
      ++faces_of[key(f)];
    }
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      if (instances[f] && faces_of.at(key(f)) < min_object_faces_) instances[f] = 0;
    SemanticMesh by_object;
    by_object.faces = m.faces;
    by_object.face_label = m.face_label;
    by_object.face_instance = std::move(instances);
    return splitMeshParts(by_object, true);
  }

  /// The whole layer, its arrays formatted side by side. `parts` holds what the text's
  /// arrays refer to until it is written.
  usd::LayerText layer(const SemanticMesh& m, const std::vector<MeshPart>& parts) const {
    std::vector<std::string> class_names;
    for (const MeshPart& p : parts) class_names.push_back(className(p.label));
    const auto class_ids = uniqueIdentifiers(class_names);
    usd::LayerText o;
    o += "#usda 1.0\n(\n    defaultPrim = \"World\"\n    metersPerUnit = 1\n    upAxis = \"Z\"\n"
         "    doc = \"semesh semantic mesh: one Mesh per object under /World/Semantics/<class>\"\n)\n\n";
    o += "def Xform \"World\"\n{\n    def Scope \"Semantics\"\n    {\n";
    std::size_t i = 0;
    while (i < parts.size()) {
      const std::uint16_t label = parts[i].label;
      const std::string& cls = className(label);
      o += "        def Scope " + quoted(class_ids.at(cls)) + " (\n            customData = {\n" +
           "                string className = " + quoted(cls) + "\n" +
           "                int classId = " + std::to_string(label == kNoLabel ? -1 : static_cast<int>(label)) + "\n" +
           "            }\n        )\n        {\n";
      const ClassInfo* info = label == kNoLabel ? nullptr : classes_.find(label);
      const bool thing = info && info->is_thing;
      for (int object = 1; i < parts.size() && parts[i].label == label; ++i) {
        // Objects are numbered within their class (bench_1, bench_2, ...); the map's
        // instance id stays in customData. A thing class's faces in no object: remainder.
        const std::string name = !thing ? class_ids.at(cls) : parts[i].instance ? class_ids.at(cls) + "_" + std::to_string(object++) : "remainder";
        writeMesh(o, m, parts[i], cls, name);
      }
      o += "        }\n";
    }
    o += "    }\n}\n";
    o.format();
    return o;
  }

  void writeMesh(usd::LayerText& t, const SemanticMesh& m, const MeshPart& p, const std::string& cls, const std::string& name) const {
    const int class_id = p.label == kNoLabel ? -1 : static_cast<int>(p.label);
    char buf[128];
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (std::uint32_t v : p.vertices) {
      lo = lo.cwiseMin(m.vertices[v].getVector3fMap());
      hi = hi.cwiseMax(m.vertices[v].getVector3fMap());
    }
    const std::string in = "            ";
    t += in + "def Mesh " + quoted(name) + " (\n" + in + "    customData = {\n" + in + "        string className = " + quoted(cls) + "\n" + in +
         "        int classId = " + std::to_string(class_id) + "\n" + in + "        int instanceId = " + std::to_string(p.instance) + "\n" + in +
         "    }\n" + in + ")\n" + in + "{\n";
    std::snprintf(buf, sizeof buf, "float3[] extent = [(%.6g, %.6g, %.6g), (%.6g, %.6g, %.6g)]\n", lo.x(), lo.y(), lo.z(), hi.x(), hi.y(),
                  hi.z());
    t += in + "    " + buf;
    // The arrays are most of the file: written as printf's %.Ng would (appendGeneral, the
    // same text without its format parsing, locale and exact-rounding cost), in chunks
    // formatted side by side (layer_text.hpp).
    t += in + "    int[] faceVertexCounts = [";
    t.array(p.faces.size(), [](std::string& o, std::size_t f) { o += f ? ", 3" : "3"; });
    t += "]\n" + in + "    int[] faceVertexIndices = [";
    t.array(p.faces.size(), [&p](std::string& o, std::size_t f) {
      if (f) o += ", ";
      appendInt(o, p.faces[f][0]);
      o += ", ";
      appendInt(o, p.faces[f][1]);
      o += ", ";
      appendInt(o, p.faces[f][2]);
    });
    t += "]\n" + in + "    normal3f[] normals = [";
    t.array(p.vertices.size(), [&m, &p](std::string& o, std::size_t k) {
      const MeshVertex& v = m.vertices[p.vertices[k]];
      appendTuple(o, k, v.normal_x, v.normal_y, v.normal_z, 5);
    });
    t += "] (\n" + in + "        interpolation = \"vertex\"\n" + in + "    )\n";
    t += in + "    point3f[] points = [";
    t.array(p.vertices.size(), [&m, &p](std::string& o, std::size_t k) {
      const MeshVertex& v = m.vertices[p.vertices[k]];
      appendTuple(o, k, v.x, v.y, v.z, 7);
    });
    t += "]\n" + in + "    color3f[] primvars:displayColor = [";
    const auto instance_rgb = p.instance ? distinctColour(p.instance) : std::array<std::uint8_t, 3>{{180, 180, 180}};
    const bool by_instance = colour_ == "instance";
    t.array(p.vertices.size(), [&m, &p, instance_rgb, by_instance](std::string& o, std::size_t k) {
      const MeshVertex& v = m.vertices[p.vertices[k]];
      appendColour(o, k, by_instance ? instance_rgb : std::array<std::uint8_t, 3>{{v.r, v.g, v.b}});
    });
    t += "] (\n" + in + "        interpolation = \"vertex\"\n" + in + "    )\n";
    t += in + "    float[] primvars:s_sem = [";
    t.array(p.vertices.size(), [&m, &p](std::string& o, std::size_t k) {
      if (k) o += ", ";
      appendG(o, m.vertices[p.vertices[k]].s_sem, 6);  // what ostream << float writes
    });
    t += "] (\n" + in + "        interpolation = \"vertex\"\n" + in + "    )\n";
    t += in + "    float[] primvars:s_geom = [";
    t.array(p.vertices.size(), [&m, &p](std::string& o, std::size_t k) {
      if (k) o += ", ";
      appendG(o, m.vertices[p.vertices[k]].s_geom, 6);
    });
    t += "] (\n" + in + "        interpolation = \"vertex\"\n" + in + "    )\n";
    t += in + "    int primvars:semantics:classId = " + std::to_string(class_id) + " (\n" + in + "        interpolation = \"constant\"\n" + in + "    )\n";
    t += in + "    string semantics:class = " + quoted(cls) + "\n";
    t += in + "    int semantics:instanceId = " + std::to_string(p.instance) + "\n";
    t += in + "    uniform token subdivisionScheme = \"none\"\n" + in + "}\n";
  }

  const ClassTable& classes_;
  std::string file_, path_, usdz_path_;
  bool usdz_ = false;
  std::string colour_;
  std::size_t min_object_faces_ = 20;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::text("file", "mesh.usda", "output layer (.usda text), relative to the run's output folder"),
          ParamSpec::boolean("usdz", false, "also package the layer as .usdz beside it (the same bytes again, zipped)"),
          ParamSpec::integer("min_object_faces", 20, "a thing instance with fewer faces joins its class's remainder mesh").range(0, 1000000000),
          ParamSpec::text("colour", "class", "displayColor: class colours or instance colours").oneOf({"class", "instance"})};
}

}  // namespace

SEMESH_PLUGIN(UsdExporter, "usd", semesh::StageKind::Exporter,
              "USD layer (.usda, .usdz): one Mesh per object under /World/Semantics/<class>, with class and instance metadata", schema)
