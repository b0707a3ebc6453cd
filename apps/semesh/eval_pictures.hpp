#pragma once
// Pictures beside evaluation numbers (`eval mesh --pictures`, `ablate` with pictures:
// true), drawn by the viewer's off-screen renderer.
#include <string>
#include <vector>

#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/class_table.hpp"

namespace semesh::cli {

/// PREFIX_mesh.png (the mesh by class) and PREFIX_accuracy.png / PREFIX_completeness.png
/// (the reconstruction's and the ground truth's samples coloured by their distance to the
/// other, 0 .. tau); the same camera for all. Returns the files written.
std::vector<std::string> writeEvalPictures(const SemanticMesh& mesh, const eval::MeshEvalResult& result, double tau,
                                           const ClassTable& classes, const std::string& prefix, const std::string& camera = "iso");

}  // namespace semesh::cli
