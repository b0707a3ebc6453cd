#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "semesh/point_types.hpp"

namespace semesh {

/// A triangle mesh with a class and an instance on every vertex and face.
struct SemanticMesh {
  std::vector<MeshVertex, Eigen::aligned_allocator<MeshVertex>> vertices;
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::uint16_t> face_label;
  std::vector<std::uint32_t> face_instance;

  bool empty() const { return faces.empty(); }
  void clear() {
    vertices.clear();
    faces.clear();
    face_label.clear();
    face_instance.clear();
  }
};

}  // namespace semesh
