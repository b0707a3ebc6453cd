#include "semesh/viewer/view_data.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <boost/algorithm/string/case_conv.hpp>
#include <boost/filesystem.hpp>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <vtkCellArray.h>
#include <vtkOBJReader.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

#include "semesh/errors.hpp"
#include "semesh/util/numeric.hpp"
#include "semesh/util/pcd_check.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::view {

const std::vector<float>& ViewData::property(const std::string& name, const std::string& wanted_for) const {
  auto it = properties.find(name);
  if (it == properties.end())
    throw DataError(source, "has no per-vertex property '" + name + "' (needed for " + wanted_for + "); it has: " + describeProperties());
  return it->second;
}

std::string ViewData::describeProperties() const {
  std::string s = "x, y, z";
  if (!rgb.empty()) s += ", red, green, blue";
  for (const auto& [name, values] : properties) s += ", " + name;
  return s;
}

namespace {

/// Keeps the vertices with finite positions; remaps triangles, dropping those that lost one.
void dropNonFinite(ViewData& d) {
  std::vector<std::uint32_t> remap(d.points.size(), UINT32_MAX);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < d.points.size(); ++i)
    if (d.points[i].allFinite()) remap[i] = static_cast<std::uint32_t>(kept++);
  if (kept == d.points.size()) return;
  d.skipped_points = d.points.size() - kept;
  auto compact = [&](auto& values) {
    if (values.empty()) return;
    std::size_t k = 0;
    for (std::size_t i = 0; i < remap.size(); ++i)
      if (remap[i] != UINT32_MAX) values[k++] = values[i];
    values.resize(kept);
  };
  compact(d.points);
  compact(d.rgb);
  for (auto& [name, values] : d.properties) compact(values);
  std::vector<std::array<std::uint32_t, 3>> tris;
  for (const auto& t : d.triangles)
    if (remap[t[0]] != UINT32_MAX && remap[t[1]] != UINT32_MAX && remap[t[2]] != UINT32_MAX)
      tris.push_back({{remap[t[0]], remap[t[1]], remap[t[2]]}});
  d.triangles = std::move(tris);
}

ViewData loadPly(const std::string& path) {
  const PlyData ply = readPly(path);
  const PlyElement* vertex = ply.find("vertex");
  if (!vertex || !vertex->has("x") || !vertex->has("y") || !vertex->has("z"))
    throw DataError(path, "has no vertex element with x, y, z properties");
  ViewData d;
  d.source = path;
  const auto &x = vertex->scalars.at("x"), &y = vertex->scalars.at("y"), &z = vertex->scalars.at("z");
  d.points.resize(vertex->count);
  for (std::size_t i = 0; i < vertex->count; ++i) d.points[i] = Eigen::Vector3d(x[i], y[i], z[i]).cast<float>();
  const bool colours = vertex->has("red") && vertex->has("green") && vertex->has("blue");
  if (colours) {
    const auto &r = vertex->scalars.at("red"), &g = vertex->scalars.at("green"), &b = vertex->scalars.at("blue");
    d.rgb.resize(vertex->count);
    for (std::size_t i = 0; i < vertex->count; ++i)
      d.rgb[i] = {{clampTo<std::uint8_t>(r[i]), clampTo<std::uint8_t>(g[i]), clampTo<std::uint8_t>(b[i])}};
  }
  for (const auto& [name, values] : vertex->scalars) {
    if (name == "x" || name == "y" || name == "z" || (colours && (name == "red" || name == "green" || name == "blue" || name == "alpha")))
      continue;
    d.properties[name].assign(values.begin(), values.end());
  }
  if (const PlyElement* face = ply.find("face")) {
    for (const char* list : {"vertex_indices", "vertex_index"}) {
      auto counts = face->list_counts.find(list);
      if (counts == face->list_counts.end()) continue;
      const auto& values = face->list_values.at(list);
      std::size_t at = 0;
      for (std::uint32_t n : counts->second) {
        for (std::uint32_t k = 1; k + 1 < n; ++k) {
          std::array<std::uint32_t, 3> t{};
          const std::int64_t ids[3] = {values[at], values[at + k], values[at + k + 1]};
          for (int c = 0; c < 3; ++c) {
            if (ids[c] < 0 || static_cast<std::size_t>(ids[c]) >= vertex->count)
              throw DataError(path, "a face refers to vertex " + std::to_string(ids[c]) + " of " + std::to_string(vertex->count));
            t[static_cast<std::size_t>(c)] = static_cast<std::uint32_t>(ids[c]);
          }
          d.triangles.push_back(t);
        }
        at += n;
      }
      break;
    }
  }
  return d;
}

/// One scalar of a PCD field, whatever its stored type.
double readField(const std::uint8_t* at, std::uint8_t type) {
  switch (type) {
    case pcl::PCLPointField::INT8: { std::int8_t v; std::memcpy(&v, at, 1); return v; }
    case pcl::PCLPointField::UINT8: return *at;
    case pcl::PCLPointField::INT16: { std::int16_t v; std::memcpy(&v, at, 2); return v; }
    case pcl::PCLPointField::UINT16: { std::uint16_t v; std::memcpy(&v, at, 2); return v; }
    case pcl::PCLPointField::INT32: { std::int32_t v; std::memcpy(&v, at, 4); return v; }
    case pcl::PCLPointField::UINT32: { std::uint32_t v; std::memcpy(&v, at, 4); return v; }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, at, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, at, 8); return v; }
    default: return NAN;
  }
}

std::size_t fieldSize(std::uint8_t type) {
  switch (type) {
    case pcl::PCLPointField::INT8:
    case pcl::PCLPointField::UINT8: return 1;
    case pcl::PCLPointField::INT16:
    case pcl::PCLPointField::UINT16: return 2;
    case pcl::PCLPointField::FLOAT64: return 8;
    default: return 4;
  }
}

ViewData loadPcd(const std::string& path) {
  pcl::PCLPointCloud2 cloud;
  loadPcdChecked(path, cloud);
  ViewData d;
  d.source = path;
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  const pcl::PCLPointField *fx = nullptr, *fy = nullptr, *fz = nullptr;
  for (const auto& f : cloud.fields) {
    if (f.name == "x") fx = &f;
    if (f.name == "y") fy = &f;
    if (f.name == "z") fz = &f;
  }
  if (!fx || !fy || !fz) throw DataError(path, "has no x, y, z fields");
  if (cloud.data.size() < n * cloud.point_step) throw DataError(path, "holds fewer bytes than its header's points need");
  for (const auto& f : cloud.fields)
    if (f.offset + fieldSize(f.datatype) > cloud.point_step)
      throw DataError(path, "field '" + f.name + "' lies beyond the point size");
  d.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = cloud.data.data() + i * cloud.point_step;
    d.points[i] = Eigen::Vector3d(readField(p + fx->offset, fx->datatype), readField(p + fy->offset, fy->datatype),
                                  readField(p + fz->offset, fz->datatype))
                      .cast<float>();
  }
  for (const auto& f : cloud.fields) {
    if (f.name == "x" || f.name == "y" || f.name == "z" || f.name == "_" || f.count != 1) continue;
    if (f.name == "rgb" || f.name == "rgba") {  // packed 0x00RRGGBB in 4 bytes
      d.rgb.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        std::uint32_t v;
        std::memcpy(&v, cloud.data.data() + i * cloud.point_step + f.offset, 4);
        d.rgb[i] = {{static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v)}};
      }
      continue;
    }
    auto& values = d.properties[f.name];
    values.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      values[i] = static_cast<float>(readField(cloud.data.data() + i * cloud.point_step + f.offset, f.datatype));
  }
  return d;
}

ViewData loadObj(const std::string& path) {
  auto reader = vtkSmartPointer<vtkOBJReader>::New();
  reader->SetFileName(path.c_str());
  auto triangulate = vtkSmartPointer<vtkTriangleFilter>::New();
  triangulate->SetInputConnection(reader->GetOutputPort());
  triangulate->Update();
  vtkPolyData* poly = triangulate->GetOutput();
  if (!poly || poly->GetNumberOfPoints() == 0) throw DataError(path, "holds no vertices readable as OBJ");
  ViewData d;
  d.source = path;
  d.points.resize(static_cast<std::size_t>(poly->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    d.points[static_cast<std::size_t>(i)] = Eigen::Vector3d(p[0], p[1], p[2]).cast<float>();
  }
  vtkCellArray* polys = poly->GetPolys();
  polys->InitTraversal();
  vtkIdType count = 0;
  const vtkIdType* ids = nullptr;
  while (polys->GetNextCell(count, ids))
    if (count == 3)
      d.triangles.push_back({{static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]), static_cast<std::uint32_t>(ids[2])}});
  return d;
}

/// KITTI's velodyne .bin: float32 x y z intensity per point, nothing else.
ViewData loadKittiBin(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (raw.size() % 16 != 0)
    throw DataError(path, "a KITTI .bin holds float32 x y z intensity records (16 bytes); this one has " + std::to_string(raw.size()) + " bytes");
  ViewData d;
  d.source = path;
  const std::size_t n = raw.size() / 16;
  d.points.resize(n);
  auto& intensity = d.properties["intensity"];
  intensity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    float r[4];
    std::memcpy(r, raw.data() + 16 * i, sizeof r);
    d.points[i] = Eigen::Vector3f(r[0], r[1], r[2]);
    intensity[i] = r[3];
  }
  return d;
}

}  // namespace

ViewData loadViewData(const std::string& path) {
  if (!boost::filesystem::is_regular_file(path)) throw DataError(path, "does not exist or is not a file");
  const std::string ext = boost::algorithm::to_lower_copy(boost::filesystem::path(path).extension().string());
  ViewData d;
  if (ext == ".ply") d = loadPly(path);
  else if (ext == ".pcd") d = loadPcd(path);
  else if (ext == ".obj") d = loadObj(path);
  else if (ext == ".bin") d = loadKittiBin(path);
  else throw DataError(path, "has an extension semesh cannot show (it reads .ply, .pcd, .obj and KITTI .bin)");
  dropNonFinite(d);
  return d;
}

ViewData viewDataFromMesh(const SemanticMesh& mesh, const std::string& source) {
  ViewData d;
  d.source = source;
  const std::size_t n = mesh.vertices.size();
  d.points.resize(n);
  d.rgb.resize(n);
  auto& label = d.properties["label"];
  auto& instance = d.properties["instance"];
  auto& s_sem = d.properties["s_sem"];
  auto& s_geom = d.properties["s_geom"];
  label.resize(n);
  instance.resize(n);
  s_sem.resize(n);
  s_geom.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const MeshVertex& v = mesh.vertices[i];
    d.points[i] = Eigen::Vector3f(v.x, v.y, v.z);
    d.rgb[i] = {{v.r, v.g, v.b}};
    label[i] = v.label;
    instance[i] = static_cast<float>(v.instance);
    s_sem[i] = v.s_sem;
    s_geom[i] = v.s_geom;
  }
  d.triangles = mesh.faces;
  dropNonFinite(d);
  return d;
}

}  // namespace semesh::view
