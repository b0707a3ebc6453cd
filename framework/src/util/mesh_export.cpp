#include "semesh/util/mesh_export.hpp"

#include <cctype>
#include <fstream>
#include <set>

#include <boost/filesystem.hpp>

#include "semesh/errors.hpp"

namespace fs = boost::filesystem;

namespace semesh {

std::string prepareOutputFile(const std::string& out_dir, const std::string& file) {
  fs::path p(file);
  if (!p.is_absolute()) p = fs::path(out_dir.empty() ? "." : out_dir) / p;
  p = fs::absolute(p).lexically_normal();  // so that paths derived from it stay put
  boost::system::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) throw DataError(p.string(), "cannot create the output folder " + p.parent_path().string() + ": " + ec.message());
  if (fs::is_directory(p)) throw DataError(p.string(), "is a folder, not a file");
  const bool existed = fs::exists(p);
  {
    std::ofstream probe(p.string(), std::ios::app | std::ios::binary);
    if (!probe) throw DataError(p.string(), "cannot be written (permissions? a read-only disk?)");
  }
  if (!existed) fs::remove(p, ec);
  return p.string();
}

std::vector<MeshPart> splitMeshParts(const SemanticMesh& mesh, bool by_instance) {
  std::map<std::pair<std::uint16_t, std::uint32_t>, std::size_t> index;
  std::vector<MeshPart> parts;
  std::vector<std::map<std::uint32_t, std::uint32_t>> local;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::uint16_t label = f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel;
    const std::uint32_t inst = by_instance && f < mesh.face_instance.size() ? mesh.face_instance[f] : 0u;
    index.try_emplace({label, inst}, index.size());
  }
  // Ordered by (label, instance), not by first appearance.
  std::size_t order = 0;
  for (auto& kv : index) kv.second = order++;
  parts.resize(index.size());
  local.resize(index.size());
  for (const auto& [key, i] : index) {
    parts[i].label = key.first;
    parts[i].instance = key.second;
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::uint16_t label = f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel;
    const std::uint32_t inst = by_instance && f < mesh.face_instance.size() ? mesh.face_instance[f] : 0u;
    const std::size_t i = index.at({label, inst});
    std::array<std::uint32_t, 3> tri;
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = local[i].try_emplace(mesh.faces[f][static_cast<std::size_t>(k)], static_cast<std::uint32_t>(parts[i].vertices.size()));
      if (fresh) parts[i].vertices.push_back(mesh.faces[f][static_cast<std::size_t>(k)]);
      tri[static_cast<std::size_t>(k)] = it->second;
    }
    parts[i].faces.push_back(tri);
  }
  return parts;
}

std::string sanitizeIdentifier(const std::string& name) {
  std::string out;
  for (unsigned char c : name) out += std::isalnum(c) && c < 128 ? static_cast<char>(c) : '_';
  if (out.empty()) return "_";
  if (std::isdigit(static_cast<unsigned char>(out[0]))) out = "_" + out;
  return out;
}

std::map<std::string, std::string> uniqueIdentifiers(const std::vector<std::string>& names) {
  std::map<std::string, std::string> out;
  std::set<std::string> used;
  for (const std::string& n : names) {
    if (out.count(n)) continue;
    const std::string base = sanitizeIdentifier(n);
    std::string id = base;
    for (int k = 2; used.count(id); ++k) id = base + "_" + std::to_string(k);
    used.insert(id);
    out[n] = id;
  }
  return out;
}

}  // namespace semesh
