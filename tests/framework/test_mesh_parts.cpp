// splitMeshParts, the exporters' split of a mesh into (label, instance) parts, against the
// plain computation it replaced: ordered maps from (label, instance) to part and, per part,
// from mesh vertex to part vertex.
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "semesh/util/mesh_export.hpp"

using namespace semesh;

namespace {

std::vector<MeshPart> referenceSplit(const SemanticMesh& mesh, bool by_instance) {
  std::map<std::pair<std::uint16_t, std::uint32_t>, std::vector<std::size_t>> faces_of;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::uint16_t label = f < mesh.face_label.size() ? mesh.face_label[f] : kNoLabel;
    const std::uint32_t inst = by_instance && f < mesh.face_instance.size() ? mesh.face_instance[f] : 0u;
    faces_of[{label, inst}].push_back(f);
  }
  std::vector<MeshPart> parts;
  for (const auto& [key, faces] : faces_of) {
    MeshPart part;
    part.label = key.first;
    part.instance = key.second;
    std::map<std::uint32_t, std::uint32_t> local;
    for (std::size_t f : faces) {
      std::array<std::uint32_t, 3> tri;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh.faces[f][k];
        auto [it, fresh] = local.try_emplace(v, static_cast<std::uint32_t>(part.vertices.size()));
        if (fresh) part.vertices.push_back(v);
        tri[k] = it->second;
      }
      part.faces.push_back(tri);
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

/// Faces in runs of one (label, instance), as a mesher emits them, with strays and shared
/// vertices; the last faces carry no label or instance (shorter label arrays).
SemanticMesh patchworkMesh(std::uint32_t seed) {
  std::mt19937 rng(seed);
  SemanticMesh m;
  std::uniform_int_distribution<std::uint32_t> vertex(0, 4000), run(1, 40), label(0, 6), instance(0, 3);
  std::uint16_t l = 0;
  std::uint32_t inst = 0;
  for (int f = 0; f < 20000; ++f) {
    if (f % static_cast<int>(run(rng)) == 0) {
      l = label(rng) == 6 ? kNoLabel : static_cast<std::uint16_t>(label(rng));
      inst = instance(rng);
    }
    m.faces.push_back({vertex(rng), vertex(rng), vertex(rng)});
    if (f < 19900) m.face_label.push_back(l);
    if (f < 19800) m.face_instance.push_back(inst);
  }
  return m;
}

}  // namespace

TEST(MeshParts, SplitIsTheOrderedMapSplit) {
  for (std::uint32_t seed : {1u, 2u, 3u})
    for (bool by_instance : {false, true}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (by_instance ? ", by instance" : ", by class"));
      const SemanticMesh mesh = patchworkMesh(seed);
      const std::vector<MeshPart> got = splitMeshParts(mesh, by_instance), want = referenceSplit(mesh, by_instance);
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].label, want[i].label);
        EXPECT_EQ(got[i].instance, want[i].instance);
        EXPECT_EQ(got[i].vertices, want[i].vertices);
        EXPECT_EQ(got[i].faces, want[i].faces);
      }
    }
  EXPECT_TRUE(splitMeshParts(SemanticMesh{}, true).empty());
}
