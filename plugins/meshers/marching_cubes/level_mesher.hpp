#pragma once
// Marching cubes where the map has two levels (class-adaptive resolution, the map's
// `fine()` level): the levels meet without cracks.
//
// The fine lattice halves the coarse one and contains it (fine point 2v is coarse point v),
// so a coarse cell holds 3^3 fine points. The rule, per coarse cell of a block:
//  - *refined*: all 27 of its fine points are observed. Its eight fine sub-cells are
//    meshed by ordinary marching cubes on the fine samples.
//  - *transition*: not refined, but one of its edges belongs to a refined cell (the edge is
//    split at its fine midpoint; a face shared with a refined cell carries all nine fine
//    samples). Its surface is made from its faces' contours: on every face, the
//    crossings of the face's boundary (corners, and the midpoints of split edges) are
//    joined around each run of positive samples, which is the rule VTK's case table
//    follows on every ambiguous face (checked by a test), and a nine-sample face is four
//    squares under the same rule, as the fine cells beside it see it. The contour segments
//    close into loops on the cell's surface and each loop is filled with triangles. Both
//    cells that share a face see the same samples and the same rule, so their edges meet.
//  - otherwise an ordinary coarse cell.
// A coarse point takes its fine sample's value where that is observed, its coarse voxel's
// otherwise, for every cell that has it as a corner, so that all cells agree.
//
// Vertices are keyed by their edge and level (coarse edge keys are those of block_mesher,
// so blocks far from any fine block weld with these as before); loop centres by cell.
#include "block_mesher.hpp"

namespace semesh::mc {

/// True when the map's finer level has blocks close enough to coarse block `index` to
/// change its mesh (cells of the block or of its neighbours that touch it may be refined).
bool nearFineLevel(const SemanticMap& map, const BlockIndex& index);

/// True when the map's finer level has a block inside coarse block `index`: a change there
/// reaches the meshes of the block's 26 neighbours, not only its -x/-y/-z ones.
bool hasFineBlocks(const SemanticMap& map, const BlockIndex& index);

/// meshBlock for a block near the finer level (same output conventions).
void meshBlockAcrossLevels(const SemanticMap& map, const BlockIndex& index, const ColourTable& colours,
                           const MesherParams& params, BlockMesh& out);

/// The key of a vertex on the fine lattice edge from fine point u along `axis`.
std::uint64_t fineEdgeKey(const Eigen::Vector3i& u, int axis);

}  // namespace semesh::mc
