#include "mesh_assembly.hpp"

#include <map>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include <meshoptimizer.h>

namespace semesh::mc {

void assemble(const std::vector<const BlockMesh*>& blocks, SemanticMesh& out) {
  out.clear();
  std::size_t vertices = 0, triangles = 0;
  for (const BlockMesh* b : blocks) {
    vertices += b->vertices.size();
    triangles += b->triangles.size();
  }
  std::unordered_map<std::uint64_t, std::uint32_t> welded;
  welded.reserve(vertices);
  out.vertices.reserve(vertices);
  out.faces.reserve(triangles);
  out.face_label.reserve(triangles);
  out.face_instance.reserve(triangles);
  std::vector<std::uint32_t> global;
  for (const BlockMesh* b : blocks) {
    global.resize(b->vertices.size());
    for (std::size_t i = 0; i < b->vertices.size(); ++i) {
      auto [it, fresh] = welded.try_emplace(b->edge_keys[i], static_cast<std::uint32_t>(out.vertices.size()));
      if (fresh) out.vertices.push_back(b->vertices[i]);
      global[i] = it->second;
    }
    for (std::size_t t = 0; t < b->triangles.size(); ++t) {
      const auto& tri = b->triangles[t];
      out.faces.push_back({global[tri[0]], global[tri[1]], global[tri[2]]});
      out.face_label.push_back(b->triangle_label[t]);
      out.face_instance.push_back(b->triangle_instance[t]);
    }
  }
}

void computeVertexNormals(SemanticMesh& mesh) {
  std::vector<Eigen::Vector3f> n(mesh.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f a = mesh.vertices[f[0]].getVector3fMap(), b = mesh.vertices[f[1]].getVector3fMap(),
                          c = mesh.vertices[f[2]].getVector3fMap();
    const Eigen::Vector3f fn = (b - a).cross(c - a);  // length = twice the area: area weighting
    for (std::uint32_t i : f) n[i] += fn;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const float len = n[i].norm();
    const Eigen::Vector3f u = len > 0 ? Eigen::Vector3f(n[i] / len) : Eigen::Vector3f::Zero();
    mesh.vertices[i].normal_x = u.x();
    mesh.vertices[i].normal_y = u.y();
    mesh.vertices[i].normal_z = u.z();
  }
}

void compactVertices(SemanticMesh& mesh) {
  std::vector<std::uint32_t> remap(mesh.vertices.size(), UINT32_MAX);
  std::uint32_t next = 0;
  for (const auto& f : mesh.faces)
    for (std::uint32_t i : f)
      if (remap[i] == UINT32_MAX) remap[i] = 0;  // used
  decltype(mesh.vertices) kept;
  kept.reserve(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (remap[i] != UINT32_MAX) {
      remap[i] = next++;
      kept.push_back(mesh.vertices[i]);
    }
  for (auto& f : mesh.faces)
    for (auto& i : f) i = remap[i];
  mesh.vertices.swap(kept);
}

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

/// Keeps the faces for which keep[i] is true (labels follow), then compacts vertices.
std::size_t keepFaces(SemanticMesh& mesh, const std::vector<bool>& keep) {
  std::size_t w = 0;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    if (keep[i]) {
      mesh.faces[w] = mesh.faces[i];
      mesh.face_label[w] = mesh.face_label[i];
      mesh.face_instance[w] = mesh.face_instance[i];
      ++w;
    }
  const std::size_t removed = mesh.faces.size() - w;
  mesh.faces.resize(w);
  mesh.face_label.resize(w);
  mesh.face_instance.resize(w);
  compactVertices(mesh);
  return removed;
}

}  // namespace

std::size_t dropSmallComponents(SemanticMesh& mesh, std::size_t min_triangles) {
  if (min_triangles <= 1 || mesh.faces.empty()) return 0;
  UnionFind uf(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    uf.unite(f[0], f[1]);
    uf.unite(f[1], f[2]);
  }
  std::vector<std::size_t> size(mesh.vertices.size(), 0);
  for (const auto& f : mesh.faces) ++size[uf.find(f[0])];
  std::vector<bool> keep(mesh.faces.size());
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) keep[i] = size[uf.find(mesh.faces[i][0])] >= min_triangles;
  return keepFaces(mesh, keep);
}

std::size_t decimateByPart(SemanticMesh& mesh, double keep_ratio, double max_error) {
  if (keep_ratio >= 1.0 || mesh.faces.empty()) return 0;
  std::map<std::pair<std::uint16_t, std::uint32_t>, std::vector<std::uint32_t>> parts;  // ordered: deterministic
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    auto& idx = parts[{mesh.face_label[i], mesh.face_instance[i]}];
    idx.insert(idx.end(), mesh.faces[i].begin(), mesh.faces[i].end());
  }
  const std::size_t before = mesh.faces.size();
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::uint16_t> labels;
  std::vector<std::uint32_t> instances;
  for (const auto& [key, idx] : parts) {
    const auto target = static_cast<std::size_t>(static_cast<double>(idx.size() / 3) * keep_ratio) * 3;
    std::vector<std::uint32_t> out(idx.size());
    // Borders of a part (edges with one triangle in it) are locked: neighbouring parts
    // stay welded and the class boundaries stay where they were.
    const std::size_t n = meshopt_simplify(out.data(), idx.data(), idx.size(), &mesh.vertices[0].x, mesh.vertices.size(),
                                           sizeof(MeshVertex), std::max<std::size_t>(3, target), static_cast<float>(max_error),
                                           meshopt_SimplifyLockBorder, nullptr);
    for (std::size_t t = 0; t + 2 < n; t += 3) {
      faces.push_back({out[t], out[t + 1], out[t + 2]});
      labels.push_back(key.first);
      instances.push_back(key.second);
    }
  }
  mesh.faces.swap(faces);
  mesh.face_label.swap(labels);
  mesh.face_instance.swap(instances);
  compactVertices(mesh);
  return before - mesh.faces.size();
}

}  // namespace semesh::mc
