// Conversions between the C++ side and Python's: JSON documents and meshes.
#include <memory>

#include "bindings.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::py {

pyb::object toPython(const nlohmann::json& j) {
  // Through the json module: exact for every JSON value and cheap next to a run.
  return pyb::module_::import("json").attr("loads")(j.dump());
}

nlohmann::json fromPython(const pyb::handle& o) {
  return nlohmann::json::parse(pyb::module_::import("json").attr("dumps")(o).cast<std::string>());
}

namespace {

/// An array of `rows` x `cols` (cols 0: one-dimensional) of T, filled by `fill(row, out)`.
template <typename T, typename Fill>
pyb::array_t<T> table(std::size_t rows, std::size_t cols, Fill fill) {
  std::vector<pyb::ssize_t> shape{static_cast<pyb::ssize_t>(rows)};
  if (cols) shape.push_back(static_cast<pyb::ssize_t>(cols));
  pyb::array_t<T> a(shape);
  T* out = a.mutable_data();
  for (std::size_t r = 0; r < rows; ++r) fill(r, out + r * (cols ? cols : 1));
  return a;
}

}  // namespace

pyb::dict meshArrays(SemanticMesh&& mesh) {
  const auto& v = mesh.vertices;
  pyb::dict d;
  d["vertices"] = table<double>(v.size(), 3, [&](std::size_t i, double* o) {
    o[0] = v[i].x;
    o[1] = v[i].y;
    o[2] = v[i].z;
  });
  d["normals"] = table<float>(v.size(), 3, [&](std::size_t i, float* o) {
    o[0] = v[i].normal_x;
    o[1] = v[i].normal_y;
    o[2] = v[i].normal_z;
  });
  d["colors"] = table<std::uint8_t>(v.size(), 3, [&](std::size_t i, std::uint8_t* o) {
    o[0] = v[i].r;
    o[1] = v[i].g;
    o[2] = v[i].b;
  });
  d["labels"] = table<std::uint16_t>(v.size(), 0, [&](std::size_t i, std::uint16_t* o) { *o = v[i].label; });
  d["instances"] = table<std::uint32_t>(v.size(), 0, [&](std::size_t i, std::uint32_t* o) { *o = v[i].instance; });
  d["s_sem"] = table<float>(v.size(), 0, [&](std::size_t i, float* o) { *o = v[i].s_sem; });
  d["s_geom"] = table<float>(v.size(), 0, [&](std::size_t i, float* o) { *o = v[i].s_geom; });
  // The faces' buffer is handed over as it is (three uint32 a face, read as int32: a mesh
  // has fewer than 2^31 vertices); the capsule frees it with the array.
  auto* faces = new std::vector<std::array<std::uint32_t, 3>>(std::move(mesh.faces));
  pyb::capsule owner(faces, [](void* p) { delete static_cast<std::vector<std::array<std::uint32_t, 3>>*>(p); });
  d["faces"] = pyb::array_t<std::int32_t>({static_cast<pyb::ssize_t>(faces->size()), pyb::ssize_t{3}},
                                         reinterpret_cast<const std::int32_t*>(faces->data()), owner);
  auto* labels = new std::vector<std::uint16_t>(std::move(mesh.face_label));
  d["face_labels"] = pyb::array_t<std::uint16_t>({static_cast<pyb::ssize_t>(labels->size())}, labels->data(),
                                                 pyb::capsule(labels, [](void* p) { delete static_cast<std::vector<std::uint16_t>*>(p); }));
  auto* instances = new std::vector<std::uint32_t>(std::move(mesh.face_instance));
  d["face_instances"] = pyb::array_t<std::uint32_t>({static_cast<pyb::ssize_t>(instances->size())}, instances->data(),
                                                    pyb::capsule(instances, [](void* p) { delete static_cast<std::vector<std::uint32_t>*>(p); }));
  return d;
}

namespace {

template <typename T>
pyb::array_t<T, pyb::array::c_style | pyb::array::forcecast> column(const pyb::dict& d, const char* key, std::size_t rows, std::size_t cols) {
  if (!d.contains(key)) throw pyb::value_error(std::string("the mesh has no '") + key + "'");
  auto a = pyb::array_t<T, pyb::array::c_style | pyb::array::forcecast>::ensure(d[key]);
  if (!a) throw pyb::value_error(std::string("mesh '") + key + "' is not a numeric array");
  const bool ok = cols ? (a.ndim() == 2 && a.shape(0) == static_cast<pyb::ssize_t>(rows) && a.shape(1) == static_cast<pyb::ssize_t>(cols))
                       : (a.ndim() == 1 && a.shape(0) == static_cast<pyb::ssize_t>(rows));
  if (!ok) throw pyb::value_error(std::string("mesh '") + key + "' must have " + std::to_string(rows) + (cols ? " x " + std::to_string(cols) : "") + " entries");
  return a;
}

/// The arrays of meshArrays back into a SemanticMesh (for writing it as the ply exporter does).
SemanticMesh meshFromArrays(const pyb::dict& d) {
  const auto vertices = column<double>(d, "vertices", d.contains("vertices") ? pyb::array(d["vertices"]).shape(0) : 0, 3);
  const std::size_t n = vertices.shape(0);
  const auto faces = column<std::int64_t>(d, "faces", d.contains("faces") ? pyb::array(d["faces"]).shape(0) : 0, 3);
  const std::size_t m = faces.shape(0);
  const auto normals = column<float>(d, "normals", n, 3);
  const auto colors = column<std::uint8_t>(d, "colors", n, 3);
  const auto labels = column<std::uint16_t>(d, "labels", n, 0);
  const auto instances = column<std::uint32_t>(d, "instances", n, 0);
  const auto s_sem = column<float>(d, "s_sem", n, 0), s_geom = column<float>(d, "s_geom", n, 0);
  const auto face_labels = column<std::uint16_t>(d, "face_labels", m, 0);
  const auto face_instances = column<std::uint32_t>(d, "face_instances", m, 0);
  SemanticMesh mesh;
  mesh.vertices.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    MeshVertex& v = mesh.vertices[i];
    v.x = static_cast<float>(vertices.at(i, 0));
    v.y = static_cast<float>(vertices.at(i, 1));
    v.z = static_cast<float>(vertices.at(i, 2));
    v.data[3] = 1.0f;
    v.normal_x = normals.at(i, 0);
    v.normal_y = normals.at(i, 1);
    v.normal_z = normals.at(i, 2);
    v.r = colors.at(i, 0);
    v.g = colors.at(i, 1);
    v.b = colors.at(i, 2);
    v.label = labels.at(i);
    v.instance = instances.at(i);
    v.s_sem = s_sem.at(i);
    v.s_geom = s_geom.at(i);
  }
  mesh.faces.resize(m);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int64_t idx = faces.at(f, k);
      if (idx < 0 || static_cast<std::size_t>(idx) >= n) throw pyb::value_error("face " + std::to_string(f) + " names vertex " + std::to_string(idx) + " of " + std::to_string(n));
      mesh.faces[f][k] = static_cast<std::uint32_t>(idx);
    }
  mesh.face_label.assign(face_labels.data(), face_labels.data() + m);
  mesh.face_instance.assign(face_instances.data(), face_instances.data() + m);
  return mesh;
}

}  // namespace

void addMeshIo(pyb::module_& m) {
  m.def(
      "_write_mesh_ply", [](const pyb::dict& arrays, const std::string& path) { writeSemanticMeshPly(path, meshFromArrays(arrays)); },
      pyb::arg("arrays"), pyb::arg("path"));
  m.def(
      "_read_mesh_ply", [](const std::string& path) { return meshArrays(readSemanticMeshPly(path)); }, pyb::arg("path"));
}

}  // namespace semesh::py
