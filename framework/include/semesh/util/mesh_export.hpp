#pragma once
// What mesh exporters share: checking an output path before the run, splitting a mesh
// into (class, instance) parts, and names that other tools accept.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "semesh/export.hpp"
#include "semesh/mesh.hpp"

namespace semesh {

/// `file` under `out_dir` (absolute paths are kept); creates the folders and checks that
/// the file can be written, throwing DataError naming the path otherwise. Call it from
/// Exporter::prepare so a bad path fails before the run.
SEMESH_API std::string prepareOutputFile(const std::string& out_dir, const std::string& file);

/// The faces of one (class, instance) pair with their own compact vertex list.
struct MeshPart {
  std::uint16_t label = 0;
  std::uint32_t instance = 0;
  std::vector<std::uint32_t> vertices;                  ///< indices into the whole mesh
  std::vector<std::array<std::uint32_t, 3>> faces;      ///< indices into `vertices`
};

/// Parts ordered by (label, instance); `by_instance` false merges all instances of a class.
SEMESH_API std::vector<MeshPart> splitMeshParts(const SemanticMesh& mesh, bool by_instance);

/// A valid identifier (USD prim names, OBJ groups, MTL materials): [A-Za-z_][A-Za-z0-9_]*.
/// Other characters (spaces, punctuation, each byte of a non-ASCII character) become '_';
/// a leading digit gets a '_' in front; "" becomes "_".
SEMESH_API std::string sanitizeIdentifier(const std::string& name);

/// Gives each name a unique identifier (sanitised, then _2, _3... on collisions), in the
/// order given; returns name -> identifier.
SEMESH_API std::map<std::string, std::string> uniqueIdentifiers(const std::vector<std::string>& names);

}  // namespace semesh
