// The two label rules that keep a wrong-class mask segment from leaving false objects:
// segment vetting (segment_vetting.hpp) while the map is built, label islands and the
// remainder's folding (label_islands.hpp) before the final mesh; and what the integrator
// makes of them.
#include <gtest/gtest.h>

#include "semantic_tsdf_testing.hpp"
#include "stage_factory.hpp"
#include "wall_scan.hpp"

using namespace semesh;
using namespace semesh::tsdf;
using semesh::test::wallScan;

namespace {

constexpr std::uint16_t kWall = 0, kFloor = 3, kDoor = 14, kColumn = 42, kStairs = 53;  // ADE20K; door and column are things

/// A surface voxel of `label` at (x, y, 0) whose histogram holds `votes` confidence units of it.
SemanticVoxel& put(SemanticMap& map, int x, int y, std::uint16_t label, float votes = 1.0f, std::uint16_t instance = 0) {
  SemanticVoxel& v = map.voxelAllocating(VoxelIndex(x, y, 0));
  v.weight = 1.0f;
  v.sdf = 0.0f;
  v.label = label;
  v.instance = instance;
  v.hist_label = {label, kNoLabel, kNoLabel, kNoLabel};
  v.hist_count = {static_cast<std::uint16_t>(votes * SemanticVoxel::kHistScale), 0, 0, 0};
  return v;
}

std::uint16_t labelAt(const SemanticMap& map, int x, int y) { return map.voxel(VoxelIndex(x, y, 0))->label; }
std::uint16_t instanceAt(const SemanticMap& map, int x, int y) { return map.voxel(VoxelIndex(x, y, 0))->instance; }

std::vector<std::uint8_t> thingTable() {
  std::vector<std::uint8_t> thing(0x10000, 0);
  thing[kDoor] = thing[kColumn] = 1;
  return thing;
}

}  // namespace

TEST(SegmentVetting, OnlyASettledVoxelOfAnotherClassDisagrees) {
  SemanticMap map(0.1);
  const VettingParams p;  // evidence: 3 full votes at the point's range
  const SemanticVoxel& settled = put(map, 0, 0, kWall, 0.9f);
  const SemanticVoxel& fresh = put(map, 1, 0, kWall, 0.2f);
  EXPECT_EQ(mapOpinion(settled, kWall, 0.1, p), MapOpinion::Agrees);
  EXPECT_EQ(mapOpinion(settled, kDoor, 0.1, p), MapOpinion::Disagrees);
  // Two votes' worth at this range is not settled: a wrong first frame does not lock in.
  EXPECT_EQ(mapOpinion(fresh, kDoor, 0.1, p), MapOpinion::None);
  EXPECT_EQ(mapOpinion(fresh, kWall, 0.1, p), MapOpinion::Agrees);
  EXPECT_EQ(mapOpinion(SemanticVoxel{}, kDoor, 0.1, p), MapOpinion::None);  // unlabelled
}

TEST(SegmentVetting, VetoesASegmentWhoseCheckedPointsMostlyDisagree) {
  SegmentVetting vetting;  // disagreement 0.6, min_points 20
  const std::uint64_t door = std::uint64_t{kDoor} << 32 | 7, column = std::uint64_t{kColumn} << 32 | 8, small = std::uint64_t{kDoor} << 32 | 9;
  std::vector<std::uint64_t> segment;
  std::vector<MapOpinion> opinion;
  auto add = [&](std::uint64_t s, MapOpinion o, int n) {
    for (int i = 0; i < n; ++i) {
      segment.push_back(s);
      opinion.push_back(o);
    }
  };
  add(door, MapOpinion::Disagrees, 30);    // a wall seen as a door: the map says wall
  add(door, MapOpinion::Agrees, 5);
  add(door, MapOpinion::None, 40);         // ... and new surface only this frame sees
  add(column, MapOpinion::Agrees, 30);     // a column whose mask bleeds onto the wall
  add(column, MapOpinion::Disagrees, 15);
  add(small, MapOpinion::Disagrees, 19);   // too few checked points to judge
  add(0, MapOpinion::Disagrees, 10);       // no segment
  const std::vector<std::uint8_t>& vetoed = vetting.vet(segment, opinion);
  ASSERT_EQ(vetoed.size(), segment.size());
  for (std::size_t i = 0; i < segment.size(); ++i) EXPECT_EQ(vetoed[i] != 0, segment[i] == door) << i;
  EXPECT_EQ(vetting.vetoedSegments(), 1);
  EXPECT_EQ(vetting.vetoedPoints(), 75);  // the new surface's points too
}

TEST(LabelIslands, ASmallClassPatchTakesItsOtherVotesOrItsSurroundings) {
  SemanticMap map(0.1);
  for (int x = -6; x <= 6; ++x)
    for (int y = -6; y <= 6; ++y) put(map, x, y, kWall);
  // A 2 x 2 door patch in the wall (a wrong-class segment was its only vote) ...
  for (int x = 0; x <= 1; ++x)
    for (int y = 0; y <= 1; ++y) put(map, x, y, kDoor);
  // ... one voxel of which also holds a weaker column vote.
  SemanticVoxel& mixed = map.voxelAllocating(VoxelIndex(1, 1, 0));
  mixed.hist_label[1] = kColumn;
  mixed.hist_count[1] = 100;
  // A 4 x 4 floor patch: large enough to stay (max_voxels 10).
  for (int x = -6; x <= -3; ++x)
    for (int y = -6; y <= -3; ++y) put(map, x, y, kFloor);
  LabelIslands islands(10, 0.1, LabelRule{}, thingTable());
  const IslandResult r = islands.dissolve(map);
  EXPECT_EQ(r.islands, 1);
  EXPECT_EQ(r.voxels, 4);
  EXPECT_FALSE(r.changed.empty());
  EXPECT_EQ(labelAt(map, 0, 0), kWall);     // no other votes: the surface around it
  EXPECT_EQ(labelAt(map, 1, 1), kColumn);   // its own next-best vote
  EXPECT_EQ(mixed.hist_label[0], kNoLabel);  // the island's votes are withdrawn
  EXPECT_EQ(labelAt(map, -5, -5), kFloor);
  EXPECT_EQ(labelAt(map, 6, 6), kWall);
  EXPECT_EQ(LabelIslands(0, 0.1, LabelRule{}, thingTable()).dissolve(map).islands, 0);  // off
}

TEST(LabelIslands, SegmentsTooSmallForTheirClassAreDroppedByArea) {
  SemanticMap map(0.1);
  for (int x = -8; x <= 8; ++x)
    for (int y = -8; y <= 8; ++y) put(map, x, y, kWall);
  // Door 3: 2 x 2 faces. Door 4: 2 x 4 voxels of which only two lie within the thin band
  // (the rest 1.2 voxels off the surface): two faces. Column 5: 3 x 3 faces.
  for (int x = 0; x <= 1; ++x)
    for (int y = 0; y <= 1; ++y) put(map, x, y, kDoor, 1.0f, 3);
  for (int x = 4; x <= 5; ++x)
    for (int y = 0; y <= 3; ++y) put(map, x, y, kDoor, 1.0f, 4).sdf = y == 0 ? 0.0f : 0.12f;
  for (int x = -3; x <= -1; ++x)
    for (int y = 4; y <= 6; ++y) put(map, x, y, kColumn, 1.0f, 5);
  // Stairs in two pieces, 6 + 6 faces: the class holds 12 in the whole map. Floor: 25.
  for (int x = -7; x <= -6; ++x)
    for (int y = -7; y <= -5; ++y) {
      put(map, x, y, kStairs);
      put(map, x + 10, y, kStairs);
    }
  for (int x = -4; x <= 0; ++x)
    for (int y = -5; y <= -1; ++y) put(map, x, y, kFloor);
  const IslandResult r = LabelIslands(0, 0.2, LabelRule{}, thingTable()).dropSmallSegments(map, 0.05, 5, 20);
  EXPECT_EQ(r.islands, 3);  // doors 3 and 4, the stairs
  EXPECT_EQ(r.voxels, 4 + 8 + 12);
  EXPECT_EQ(labelAt(map, 0, 0), kWall);
  EXPECT_EQ(instanceAt(map, 0, 0), 0);
  EXPECT_EQ(labelAt(map, 5, 3), kWall);
  EXPECT_EQ(labelAt(map, -7, -7), kWall);
  EXPECT_EQ(labelAt(map, 3, -5), kWall);
  EXPECT_EQ(labelAt(map, -2, 5), kColumn);  // nine faces: an object
  EXPECT_EQ(instanceAt(map, -2, 5), 5);
  EXPECT_EQ(labelAt(map, -2, -2), kFloor);  // 25 faces of stuff
  // Off: nothing dropped.
  EXPECT_EQ(LabelIslands(0, 0.2, LabelRule{}, thingTable()).dropSmallSegments(map, 0.05, 0, 0).islands, 0);
}

TEST(LabelIslands, RemainderPiecesJoinTheObjectTheyTouchOrDissolveWhenSmall) {
  SemanticMap map(0.1);
  for (int x = -8; x <= 8; ++x)
    for (int y = -8; y <= 8; ++y) put(map, x, y, kWall);
  // Column object 5 (x 0..3) and, touching it, column surface without an instance (x 4..7):
  // beyond the folding's orphan rounds, it still joins.
  for (int x = 0; x <= 7; ++x)
    for (int y = 0; y <= 3; ++y) put(map, x, y, kColumn, 1.0f, x <= 3 ? 5 : 0);
  // A 2 x 3 column remainder touching no column: a speck, dissolved.
  for (int x = -6; x <= -5; ++x)
    for (int y = -6; y <= -4; ++y) put(map, x, y, kColumn);
  // A 5 x 5 one: large enough to stay as the class's remainder (min_voxels 20).
  for (int x = -8; x <= -4; ++x)
    for (int y = 3; y <= 7; ++y) put(map, x, y, kColumn);
  LabelIslands islands(0, 0.1, LabelRule{}, thingTable());
  std::int64_t adopted = 0;
  const IslandResult r = islands.foldRemainders(map, 20, adopted);
  EXPECT_EQ(adopted, 16);
  EXPECT_EQ(instanceAt(map, 7, 3), 5);
  EXPECT_EQ(r.islands, 1);
  EXPECT_EQ(r.voxels, 6);
  EXPECT_EQ(labelAt(map, -6, -6), kWall);
  EXPECT_EQ(labelAt(map, -6, 5), kColumn);
  EXPECT_EQ(instanceAt(map, -6, 5), 0);
}

namespace {

std::unique_ptr<Integrator> makeTsdf(const std::string& yaml) {
  return test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", yaml);
}

/// wallScan's points with y < `y_max` (the left part of the wall).
LabelledCloud leftOf(LabelledCloud pts, float y_max) {
  LabelledCloud out;
  for (const LabelledPoint& p : pts)
    if (p.y < y_max) out.push_back(p);
  return out;
}

}  // namespace

TEST(SemanticTsdf, AWrongClassSegmentOnASettledWallGivesNoLabelsEvenOnNewSurface) {
  for (const bool vetting : {true, false}) {
    auto tsdf = makeTsdf(std::string("{voxel_size: 0.1, segment_vetting: ") + (vetting ? "true" : "false") + "}");
    RunReport report;
    tsdf->start(report);
    SemanticMap map(0.1);
    BlockIndexSet changed;
    // Ten scans see the wall's left part as wall; then one frame sees all of it as a door.
    for (int k = 0; k < 10; ++k) tsdf->integrate(leftOf(wallScan(kWall, 1, 1), -0.3f), Eigen::Isometry3d::Identity(), map, changed);
    tsdf->integrate(wallScan(kDoor, 9, 9), Eigen::Isometry3d::Identity(), map, changed);
    const SemanticVoxel* seen_before = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, -0.75, 0.05)));
    const SemanticVoxel* new_surface = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.55, 0.05)));
    ASSERT_TRUE(seen_before && new_surface);
    EXPECT_EQ(seen_before->label, kWall);
    EXPECT_GT(new_surface->weight, 0.0f);  // its geometry is fused either way
    EXPECT_EQ(new_surface->label, vetting ? kNoLabel : kDoor) << vetting;
    EXPECT_EQ(report.counter("integrator.segments_vetoed"), vetting ? 1 : 0);
    EXPECT_GT(report.counter("integrator.points_vetoed"), vetting ? 1000 : -1);
  }
}

TEST(SemanticTsdf, ASpeckOfAClassIsGoneFromTheFinalMap) {
  auto tsdf = makeTsdf("{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  // The wall, and one frame in which one voxel's square of it was labelled door.
  LabelledCloud pts = wallScan(kWall, 1, 1);
  for (LabelledPoint& p : pts)
    if (p.y >= 0.5f && p.y < 0.6f && p.z >= 0.0f && p.z < 0.1f) {
      p.label = kDoor;
      p.instance = 1u << 16 | 9u;
    }
  tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  const VoxelIndex speck = map.voxelIndexOf(Eigen::Vector3d(3.05, 0.55, 0.05));
  ASSERT_EQ(map.voxel(speck)->label, kDoor);
  changed.clear();
  tsdf->flush(map, changed);
  EXPECT_EQ(map.voxel(speck)->label, kWall);
  EXPECT_EQ(map.voxel(speck)->instance, 0);
  EXPECT_TRUE(changed.count(map.blockOf(speck)));
  EXPECT_GE(report.counter("integrator.label_islands"), 1);
}
