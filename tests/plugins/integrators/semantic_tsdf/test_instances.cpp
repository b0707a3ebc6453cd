// Map instances: the tracker's assignment and merging, the spatial fragment folding, and
// what the integrator makes of them (stuff without instances, fragments folded by the end).
#include <set>

#include <gtest/gtest.h>

#include "semantic_tsdf_testing.hpp"
#include "stage_factory.hpp"
#include "wall_scan.hpp"

using namespace semesh;
using namespace semesh::tsdf;
using semesh::test::wallScan;

namespace {

using Overlaps = std::vector<std::pair<std::uint16_t, std::uint32_t>>;
using Ids = std::vector<std::uint16_t>;

SegmentObservation seg(std::uint16_t label, std::uint32_t points, Overlaps overlaps = {}, std::uint16_t frame = 0) {
  return SegmentObservation{label, points, std::move(overlaps), frame};
}

constexpr std::uint16_t kWall = 0, kColumn = 42, kBench = 69;  // ADE20K: wall is stuff

}  // namespace

TEST(InstanceTracker, MatchesGreedilyAndStartsNewInstances) {
  InstanceTracker t;
  // Frame 1: two segments, nothing in the map yet -> instances 1 and 2 (small one: none).
  EXPECT_EQ(t.assign({seg(kBench, 100), seg(kColumn, 50), seg(kColumn, 3)}), (Ids{1, 2, 0}));
  // Frame 2: two segments both overlap instance 1; the bigger overlap wins it, the other
  // starts instance 3; a segment mostly on instance 2 keeps it.
  EXPECT_EQ(t.assign({seg(kBench, 100, {{1, 30}}), seg(kBench, 100, {{1, 80}}), seg(kColumn, 40, {{2, 35}, {1, 2}})}), (Ids{3, 1, 2}));
  // An overlap under min_overlap (20 %) does not match.
  EXPECT_EQ(t.assign({seg(kBench, 100, {{1, 10}})}), (Ids{4}));
  EXPECT_EQ(t.instanceCount(), 4u);
}

TEST(InstanceTracker, OneObjectInSeveralCameraFramesOfAScanKeepsOneInstance) {
  InstanceTracker t;
  t.assign({seg(kColumn, 100)});  // instance 1
  // The scan's three camera frames each show the column: every segment matches it.
  EXPECT_EQ(t.assign({seg(kColumn, 80, {{1, 60}}, 0), seg(kColumn, 90, {{1, 70}}, 1), seg(kColumn, 70, {{1, 50}}, 2)}), (Ids{1, 1, 1}));
  EXPECT_FALSE(t.seenApart(1, 1));
  // Two segments of one frame are two objects: the second does not take instance 1.
  EXPECT_EQ(t.assign({seg(kColumn, 80, {{1, 60}}, 0), seg(kColumn, 90, {{1, 30}}, 0)}), (Ids{1, 2}));
  EXPECT_TRUE(t.seenApart(1, 2));
  EXPECT_TRUE(t.seenApart(2, 1));
}

TEST(InstanceTracker, MergesInstancesThatKeepCoOccurring) {
  InstanceTracker t;  // merge_after 3
  t.assign({seg(kBench, 100)});  // instance 1
  t.assign({seg(kBench, 100)});  // instance 2, in another scan: never beside 1 in a frame
  for (int frame = 0; frame < 2; ++frame) {
    t.assign({seg(kBench, 200, {{1, 100}, {2, 90}})});
    EXPECT_TRUE(t.takeMerges().empty());
  }
  t.assign({seg(kBench, 200, {{1, 100}, {2, 90}})});
  const auto merges = t.takeMerges();
  ASSERT_EQ(merges.size(), 1u);
  EXPECT_EQ(merges[0], (std::pair<std::uint16_t, std::uint16_t>{2, 1}));
  EXPECT_EQ(t.resolve(2), 1);
  // Overlaps reported under the merged id count for the survivor.
  EXPECT_EQ(t.assign({seg(kBench, 100, {{2, 60}})}), (Ids{1}));
}

TEST(InstanceTracker, AMaskBleedingOntoANeighbourDoesNotMergeThem) {
  // Benches 1 and 2. Every frame bench 1's segment also covers a rim of bench 2 (a quarter of
  // the segment), while most of bench 2's hits are in its own segment, of the scan's other
  // camera frame.
  auto run = [](double containment) {
    InstanceParams p;
    p.merge_containment = containment;
    InstanceTracker t(p);
    t.assign({seg(kBench, 200)});
    t.assign({seg(kBench, 200)});
    for (int frame = 0; frame < 10; ++frame) t.assign({seg(kBench, 200, {{1, 150}, {2, 50}}, 0), seg(kBench, 200, {{2, 190}}, 1)});
    return t.mergeCount();
  };
  EXPECT_EQ(run(0.5), 0u);
  EXPECT_EQ(run(0.0), 1u);  // without the containment rule they would merge
}

TEST(InstanceTracker, InstancesSeenApartNeverMerge) {
  InstanceTracker t;
  EXPECT_EQ(t.assign({seg(kBench, 100), seg(kBench, 100)}), (Ids{1, 2}));  // one frame: two objects
  for (int frame = 0; frame < 6; ++frame) t.assign({seg(kBench, 200, {{1, 100}, {2, 90}})});
  EXPECT_EQ(t.mergeCount(), 0u);
  // Different classes in one frame are no evidence either way.
  EXPECT_EQ(t.assign({seg(kBench, 100), seg(kColumn, 100)}), (Ids{3, 4}));
  EXPECT_FALSE(t.seenApart(3, 4));
}

TEST(InstanceTracker, FoldsAreFollowedAndDissolvedIdsCountAsNone) {
  InstanceTracker t;
  t.assign({seg(kColumn, 100), seg(kColumn, 100), seg(kColumn, 100)});  // 1, 2, 3, apart
  t.fold(3, 1);
  t.fold(2, 0);
  EXPECT_EQ(t.resolve(3), 1);
  EXPECT_EQ(t.resolve(2), 0);
  EXPECT_EQ(t.takeMerges(), (std::vector<std::pair<std::uint16_t, std::uint16_t>>{{3, 1}, {2, 0}}));
  EXPECT_EQ(t.foldCount(), 2u);
  // A segment on the dissolved instance only starts a new one; one on 3 finds 1.
  EXPECT_EQ(t.assign({seg(kColumn, 100, {{2, 90}}), seg(kColumn, 100, {{3, 90}}, 1)}), (Ids{4, 1}));
}

TEST(InstanceTracker, BothStepsCanBeSwitchedOff) {
  InstanceParams p;
  p.consolidate = false;
  InstanceTracker t(p);
  t.assign({seg(kBench, 100)});
  t.assign({seg(kBench, 100)});
  for (int frame = 0; frame < 10; ++frame) t.assign({seg(kBench, 200, {{1, 100}, {2, 90}})});
  EXPECT_TRUE(t.takeMerges().empty());
  p.assign = false;
  InstanceTracker off(p);
  EXPECT_EQ(off.assign({seg(kBench, 100)}), (Ids{0}));
}

TEST(FragmentFolding, FragmentsJoinTheObjectTheyTouchSpecksDissolveAndPiecesOfOneObjectJoin) {
  InstanceSurfaceStats st;
  st.instances = {{1, {300, kColumn}}, {2, {12, kColumn}}, {3, {50, kColumn}}, {4, {5, kColumn}}, {5, {280, kBench}}, {6, {290, kBench}}};
  st.contacts = {{{1, 2}, 6}, {{1, 3}, 4}, {{5, 6}, 40}};
  FragmentParams p;  // fragment_voxels 40, fragment_share 0.2, min_voxels 8, touch_voxels 8
  using Folds = std::vector<std::pair<std::uint16_t, std::uint16_t>>;
  // 5 and 6 touch over 40 pairs and no frame showed them apart: one object, the larger id
  // survives. 4 touches nothing and is a speck. 2 is under 40 voxels, 3 under a fifth of 1.
  EXPECT_EQ(planFolds(st, p, [](std::uint16_t, std::uint16_t) { return false; }), (Folds{{5, 6}, {4, 0}, {2, 1}, {3, 1}}));
  // Seen apart, 5 and 6 stay two benches.
  EXPECT_EQ(planFolds(st, p, [](std::uint16_t a, std::uint16_t b) { return std::min(a, b) == 5 && std::max(a, b) == 6; }),
            (Folds{{4, 0}, {2, 1}, {3, 1}}));
  // A chain of fragments ends in the object: 7 touches only 2, which joins 1.
  st.instances[7] = {3, kColumn};
  st.contacts[{2, 7}] = 2;
  InstanceTracker t;
  t.reserveIds(7);
  for (const auto& [from, to] : planFolds(st, p, [](std::uint16_t, std::uint16_t) { return false; })) t.fold(from, to);
  EXPECT_EQ(t.resolve(7), 1);
  EXPECT_EQ(t.resolve(2), 1);
  EXPECT_EQ(t.resolve(4), 0);
}

namespace {

SemanticVoxel& setVoxel(SemanticMap& map, int x, std::uint16_t label, std::uint16_t instance, float sdf = 0.0f) {
  SemanticVoxel& v = map.voxelAllocating(VoxelIndex(x, 0, 0));
  v.weight = 1.0f;
  v.sdf = sdf;
  v.label = label;
  v.instance = instance;
  return v;
}

}  // namespace

TEST(FragmentFolding, SurfaceStatsCountTouchingSurfaceVoxelsOfOneClassAcrossBlocks) {
  SemanticMap map(0.1);
  setVoxel(map, 5, kColumn, 1, 0.5f);  // off the surface (band 0.1): not counted
  setVoxel(map, 6, kColumn, 1);
  setVoxel(map, 7, kColumn, 1);  // block 0 ends here
  setVoxel(map, 8, kColumn, 2);
  setVoxel(map, 9, kColumn, 2);
  setVoxel(map, 10, kBench, 3);  // touches 2, but another class
  const InstanceSurfaceStats st = surfaceStats(map, {BlockIndex(0, 0, 0), BlockIndex(1, 0, 0)}, 0.1);
  EXPECT_EQ(st.instances.at(1).voxels, 2u);
  EXPECT_EQ(st.instances.at(2).voxels, 2u);
  EXPECT_EQ(st.instances.at(3).label, kBench);
  ASSERT_EQ(st.contacts.size(), 1u);
  EXPECT_EQ(st.contacts.at({1, 2}), 1u);
}

TEST(FragmentFolding, OrphansOfAThingClassJoinTheInstanceTheyTouch) {
  SemanticMap map(0.1);
  setVoxel(map, 0, kColumn, 1);
  for (int x = 1; x <= 4; ++x) setVoxel(map, x, kColumn, 0);
  setVoxel(map, -1, kWall, 0);  // stuff: stays without an instance
  std::vector<std::uint8_t> thing(0x10000, 1);
  thing[kWall] = 0;
  adoptOrphans(map, {BlockIndex(-1, 0, 0), BlockIndex(0, 0, 0)}, 0.1, thing, 3);
  for (int x = 1; x <= 3; ++x) EXPECT_EQ(map.voxel(VoxelIndex(x, 0, 0))->instance, 1) << x;
  EXPECT_EQ(map.voxel(VoxelIndex(4, 0, 0))->instance, 0);  // three rounds reach three voxels
  EXPECT_EQ(map.voxel(VoxelIndex(-1, 0, 0))->instance, 0);
}

namespace {

std::unique_ptr<Integrator> makeTsdf(const std::string& yaml) {
  return test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", yaml);
}

std::set<std::uint16_t> instancesOnTheWall(const SemanticMap& map) {
  std::set<std::uint16_t> out;
  for (double y = -0.95; y < 0.95; y += 0.1)
    for (double z = -0.45; z < 0.5; z += 0.1)
      if (const SemanticVoxel* v = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, y, z))); v && v->instance) out.insert(v->instance);
  return out;
}

}  // namespace

TEST(SemanticTsdf, StuffClassesCarryNoInstances) {
  for (const bool stuff_instances : {false, true}) {
    auto tsdf = makeTsdf(std::string("{voxel_size: 0.1, stuff_instances: ") + (stuff_instances ? "true" : "false") + "}");
    RunReport report;
    tsdf->start(report);
    SemanticMap map(0.1);
    BlockIndexSet changed;
    tsdf->integrate(wallScan(kWall, 4, 5), Eigen::Isometry3d::Identity(), map, changed);
    EXPECT_EQ(instancesOnTheWall(map).size(), stuff_instances ? 2u : 0u);
    EXPECT_EQ(map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.05, 0.05)))->label, kWall);
  }
}

TEST(SemanticTsdf, MaskInstancesBecomeStableMapInstancesAndMerge) {
  auto tsdf = makeTsdf("{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  // The left half in one scan, the right half in the next: two map instances, kept although
  // the mask's own ids change from frame to frame.
  tsdf->integrate(wallScan(kBench, 4, 0), Eigen::Isometry3d::Identity(), map, changed);
  tsdf->integrate(wallScan(kBench, 0, 12), Eigen::Isometry3d::Identity(), map, changed);
  const auto two = instancesOnTheWall(map);
  EXPECT_EQ(two.size(), 2u);
  tsdf->integrate(wallScan(kBench, 7, 0), Eigen::Isometry3d::Identity(), map, changed);
  EXPECT_EQ(instancesOnTheWall(map), two);
  // Then the model sees the whole bench as one segment: after instance_merge_after frames,
  // one instance.
  for (int k = 0; k < 3; ++k) tsdf->integrate(wallScan(kBench, 20 + k, 20 + k), Eigen::Isometry3d::Identity(), map, changed);
  const auto one = instancesOnTheWall(map);
  EXPECT_EQ(one.size(), 1u);
  EXPECT_EQ(*one.begin(), *two.begin());  // the older id survives
  EXPECT_EQ(report.counter("integrator.instance_merges"), 1);
}

TEST(SemanticTsdf, ObjectsSeenAsTwoSegmentsOfOneFrameStayTwo) {
  auto tsdf = makeTsdf("{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  tsdf->integrate(wallScan(kBench, 4, 5), Eigen::Isometry3d::Identity(), map, changed);  // two benches side by side
  for (int k = 0; k < 5; ++k) tsdf->integrate(wallScan(kBench, 20 + k, 20 + k), Eigen::Isometry3d::Identity(), map, changed);
  tsdf->flush(map, changed);  // touching, but seen apart: not folded either
  EXPECT_EQ(instancesOnTheWall(map).size(), 2u);
}

TEST(SemanticTsdf, AFragmentIsFoldedIntoItsObjectByTheEnd) {
  auto tsdf = makeTsdf("{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  // A column face; the scan's second camera frame shows a corner of it as a segment of its
  // own (frame 1, id 9), which no instance matches: a fragment.
  LabelledCloud pts = wallScan(kColumn, 4, 4);
  for (LabelledPoint& p : pts)
    if (p.y >= 0.5f && p.y < 0.6f && p.z >= 0.0f && p.z < 0.1f) p.instance = 1u << 16 | 9u;
  tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  const auto before = instancesOnTheWall(map);
  EXPECT_EQ(before.size(), 2u);
  changed.clear();
  tsdf->flush(map, changed);
  const auto after = instancesOnTheWall(map);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(*after.begin(), *before.begin());
  EXPECT_FALSE(changed.empty());  // the mesher is told
  EXPECT_EQ(report.counter("integrator.instance_folds"), 1);
  // fragment_folding: false keeps it.
  auto keep = makeTsdf("{voxel_size: 0.1, fragment_folding: false, min_object_area: 0}");  // else too small to be a column
  RunReport r2;
  keep->start(r2);
  SemanticMap m2(0.1);
  keep->integrate(pts, Eigen::Isometry3d::Identity(), m2, changed);
  keep->flush(m2, changed);
  EXPECT_EQ(instancesOnTheWall(m2).size(), 2u);
}
