#include "semesh/util/mesh_export.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <limits>
#include <set>
#include <unordered_map>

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

namespace {

/// (label, instance) as one number that sorts as the pair does.
std::uint64_t partKey(std::uint16_t label, std::uint32_t instance) { return std::uint64_t{label} << 32 | instance; }

}  // namespace

std::vector<MeshPart> splitMeshParts(const SemanticMesh& mesh, bool by_instance) {
  // Arrays and one small hash table rather than ordered maps per face and per vertex: the
  // exporters split meshes of a million faces, and the maps were most of their time.
  const std::size_t face_count = mesh.faces.size();
  auto keyOf = [&](std::size_t f) {
    const std::uint16_t label = f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel;
    const std::uint32_t inst = by_instance && f < mesh.face_instance.size() ? mesh.face_instance[f] : 0u;
    return partKey(label, inst);
  };
  // Each face's part, first numbered by first appearance (a face mostly has its
  // predecessor's key), then renumbered in (label, instance) order.
  std::vector<std::uint32_t> part_of(face_count);
  std::vector<std::uint64_t> keys;
  {
    std::unordered_map<std::uint64_t, std::uint32_t> seen;
    std::uint64_t last_key = 0;
    std::uint32_t last_part = 0;
    for (std::size_t f = 0; f < face_count; ++f) {
      const std::uint64_t key = keyOf(f);
      if (f == 0 || key != last_key) {
        const auto [it, fresh] = seen.try_emplace(key, static_cast<std::uint32_t>(keys.size()));
        if (fresh) keys.push_back(key);
        last_key = key;
        last_part = it->second;
      }
      part_of[f] = last_part;
    }
  }
  std::vector<std::uint32_t> by_key(keys.size()), rank(keys.size());
  for (std::uint32_t i = 0; i < by_key.size(); ++i) by_key[i] = i;
  std::sort(by_key.begin(), by_key.end(), [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  for (std::uint32_t r = 0; r < by_key.size(); ++r) rank[by_key[r]] = r;
  std::vector<MeshPart> parts(keys.size());
  for (std::uint32_t r = 0; r < by_key.size(); ++r) {
    parts[r].label = static_cast<std::uint16_t>(keys[by_key[r]] >> 32);
    parts[r].instance = static_cast<std::uint32_t>(keys[by_key[r]]);
  }
  // The faces by part, in face order (a counting sort).
  std::vector<std::uint32_t> start(parts.size() + 1, 0);
  std::uint32_t vertex_count = 0;
  for (std::size_t f = 0; f < face_count; ++f) {
    part_of[f] = rank[part_of[f]];
    ++start[part_of[f] + 1];
    for (std::uint32_t v : mesh.faces[f]) vertex_count = std::max(vertex_count, v + 1);
  }
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<std::uint32_t> faces_by_part(face_count), fill(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < face_count; ++f) faces_by_part[fill[part_of[f]]++] = static_cast<std::uint32_t>(f);
  // A part's vertices in the order its faces first use them.
  constexpr std::uint32_t kNoPart = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> in_part(vertex_count, kNoPart), local(vertex_count);
  for (std::uint32_t i = 0; i < parts.size(); ++i) {
    MeshPart& part = parts[i];
    part.faces.reserve(start[i + 1] - start[i]);
    for (std::uint32_t e = start[i]; e < start[i + 1]; ++e) {
      std::array<std::uint32_t, 3> tri;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh.faces[faces_by_part[e]][k];
        if (in_part[v] != i) {
          in_part[v] = i;
          local[v] = static_cast<std::uint32_t>(part.vertices.size());
          part.vertices.push_back(v);
        }
        tri[k] = local[v];
      }
      part.faces.push_back(tri);
    }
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
