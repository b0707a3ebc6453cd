#pragma once
// From per-block pieces to one welded mesh, and the clean-ups users ask for.
#include <cstddef>
#include <vector>

#include "block_mesher.hpp"

namespace semesh::mc {

/// Concatenates block meshes (in the given order) and welds vertices with equal edge keys:
/// no duplicate vertices, no cracks along block borders.
void assemble(const std::vector<const BlockMesh*>& blocks, SemanticMesh& out);

/// Area-weighted vertex normals from the (consistently wound) faces.
void computeVertexNormals(SemanticMesh& mesh);

/// Removes connected components of fewer than `min_triangles` triangles; returns how many
/// triangles went. Unused vertices are dropped.
std::size_t dropSmallComponents(SemanticMesh& mesh, std::size_t min_triangles);

/// Simplifies each (class, instance) part to about `keep_ratio` of its triangles with
/// meshoptimizer, borders between parts locked so that parts stay welded and keep their
/// labels; `max_error` is meshoptimizer's relative error bound. Returns triangles removed.
std::size_t decimateByPart(SemanticMesh& mesh, double keep_ratio, double max_error);

/// Drops vertices no face uses (indices remapped, order kept).
void compactVertices(SemanticMesh& mesh);

}  // namespace semesh::mc
