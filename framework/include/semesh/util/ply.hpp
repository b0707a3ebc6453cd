#pragma once
// PLY reading and writing. Writing is binary little-endian; reading takes binary
// (either endianness) and ASCII files with any elements and properties, as written by
// Open3D, MeshLab, CloudCompare, Blender and semesh itself.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "semesh/export.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/mesh.hpp"

namespace semesh {

/// A PLY file's content: per element, each scalar property as doubles, and list
/// properties (face indices) flattened with per-row counts.
struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<std::string> property_order;
  std::map<std::string, std::vector<double>> scalars;
  std::map<std::string, std::vector<std::uint32_t>> list_counts;
  std::map<std::string, std::vector<std::int64_t>> list_values;

  bool has(const std::string& p) const { return scalars.count(p) != 0; }
};

struct PlyData {
  std::vector<PlyElement> elements;
  const PlyElement* find(const std::string& name) const;
};

/// Reads any PLY file; throws DataError naming the file and the problem.
SEMESH_API PlyData readPly(const std::string& path);

/// Writes a binary little-endian PLY with a declared header; values are written in the
/// declared order by the caller with put().
class SEMESH_API PlyWriter {
 public:
  enum class Type { Char, UChar, Short, UShort, Int, UInt, Float, Double };
  explicit PlyWriter(const std::string& path);
  void comment(const std::string& text);
  void element(const std::string& name, std::size_t count);
  void property(Type type, const std::string& name);
  void listProperty(Type count_type, Type value_type, const std::string& name);
  /// Ends the header; then put() the values row by row.
  void beginData();
  template <typename T>
  void put(T v) {
    // Gathered in a buffer and written a megabyte at a time: a stream write per value was
    // most of a mesh export's time.
    if (buffer_.size() - used_ < sizeof(T)) flushBuffer();
    std::memcpy(buffer_.data() + used_, &v, sizeof(T));
    used_ += sizeof(T);
  }
  /// Flushes, checks and puts the file in place (AtomicFile); throws DataError on a failed
  /// write, and the previous file stays. Without close() nothing replaces it.
  void close();

 private:
  void flushBuffer();

  AtomicFile file_;
  std::ostream& out_;
  std::string header_;
  std::vector<char> buffer_ = std::vector<char>(1 << 20);
  std::size_t used_ = 0;
};


/// The semesh mesh layout: vertex x y z nx ny nz red green blue label instance s_sem
/// s_geom; face vertex_indices label instance. Colours must already be in the vertices
/// by the caller (class or instance colours).
SEMESH_API void writeSemanticMeshPly(const std::string& path, const SemanticMesh& mesh);

/// Reads a triangle mesh; takes semesh's properties when present (label, instance, s_sem,
/// s_geom, normals, colours) and defaults otherwise. Polygons are fanned into triangles.
SEMESH_API SemanticMesh readSemanticMeshPly(const std::string& path);

}  // namespace semesh
