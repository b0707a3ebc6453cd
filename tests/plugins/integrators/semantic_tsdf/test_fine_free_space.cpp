// The finer level's free-space carving run blocks side by side (fine_free_space.hpp): the
// same voxels, bit for bit, as carving each ray's segments one ray after another, for one
// thread and for two, and the changed coarse blocks are those whose fine voxels moved.
#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "fine_free_space.hpp"
#include "same_voxels.hpp"

using namespace semesh;
using namespace semesh::tsdf;
using semesh::test::sameVoxels;

namespace {

constexpr double kFineVoxel = 0.05, kOffset = 0.025;  // the lattice enableFine() gives a 10 cm map

/// Six refined blocks (3 x 2 x 1) whose voxels all hold a thin surface (sdf just below 0).
SemanticMap refinedLevel(std::vector<BlockIndex>& refined) {
  SemanticMap level(kFineVoxel, kOffset);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) refined.emplace_back(x, y, 0);
  for (const BlockIndex& b : refined) {
    SemanticMap::Block& block = level.allocate(b);
    for (SemanticVoxel& v : block.voxels) {
      v.sdf = -0.01f;
      v.weight = 1.0f;
    }
  }
  return level;
}

/// The ray's parts inside each block's box in front of its band, in block order.
std::vector<FreeSegment> segmentsOf(const WorldRay& ray, std::uint32_t id, const Eigen::Vector3d& origin,
                                    const std::vector<BlockIndex>& refined, float mu, float weight) {
  std::vector<FreeSegment> out;
  const double edge = SemanticMap::kBlockEdge * kFineVoxel;
  for (std::uint32_t b = 0; b < refined.size(); ++b) {
    const Eigen::Vector3d lo = refined[b].cast<double>() * edge + Eigen::Vector3d::Constant(kOffset);
    double a = 0, z = ray.range - mu;
    for (int k = 0; k < 3; ++k) {
      double ta = (lo[k] - origin[k]) / ray.dir[k], tb = (lo[k] + edge - origin[k]) / ray.dir[k];
      if (ta > tb) std::swap(ta, tb);
      a = std::max(a, ta);
      z = std::min(z, tb);
    }
    if (a < z) out.push_back({b, id, a, z, mu, weight});
  }
  return out;
}

}  // namespace

TEST(FineFreeSpace, BlocksSideBySideCarveAsOneRayAfterAnother) {
  std::vector<BlockIndex> refined, again;
  const SemanticMap start = refinedLevel(refined);  // (maps do not copy: each run makes its own)
  const Eigen::Vector3d origin(-1.3, 0.31, 0.17);
  FusionParams rules;
  rules.epsilon = kFineVoxel;

  // Rays through the blocks to a wall 0.6 m behind them, with truncations and weights of
  // their own, so that the order each voxel takes them in shows in its bits.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> across(0.03, 0.77), height(0.03, 0.37), unit(0, 1);
  std::vector<WorldRay> rays;
  std::vector<std::vector<FreeSegment>> chunks(1);
  for (std::uint32_t i = 0; i < 3000; ++i) {
    const Eigen::Vector3d target(1.8, across(rng), height(rng));
    WorldRay ray;
    ray.dir = (target - origin).normalized();
    ray.range = (target - origin).norm();
    ray.p = origin + ray.range * ray.dir;
    rays.push_back(ray);
    const float mu = static_cast<float>(0.08 + 0.2 * unit(rng)), weight = static_cast<float>(0.3 + 2.0 * unit(rng));
    if (chunks.back().size() > 50) chunks.emplace_back();  // chunks of whole rays, as FineLevel gathers them
    for (const FreeSegment& s : segmentsOf(ray, i, origin, refined, mu, weight)) chunks.back().push_back(s);
  }

  // The serial carving: each ray's segments, one ray after another.
  SemanticMap serial = refinedLevel(again);
  std::int64_t serial_updates = 0;
  std::vector<std::int64_t> per_block(refined.size(), 0);
  for (const auto& chunk : chunks)
    for (const FreeSegment& s : chunk) {
      const std::int64_t u = carveSegment(*serial.find(refined[s.block]), refined[s.block], kFineVoxel, kOffset, origin, rays[s.ray], s, rules);
      serial_updates += u;
      per_block[s.block] += u;
    }
  ASSERT_GT(serial_updates, 10000);
  BlockIndexSet expected_changed;
  for (std::size_t b = 0; b < refined.size(); ++b)
    if (per_block[b]) expected_changed.insert(coarseOfFineBlock(refined[b]));
  EXPECT_EQ(expected_changed.size(), 2u) << "six fine blocks lie in two coarse ones";

  for (const int threads : {1, 2}) {
    SemanticMap carved = refinedLevel(again);
    BlockIndexSet changed;
    std::int64_t updates = 0;
    tbb::task_arena(threads).execute([&] { updates = carveFreeSegments(carved, refined, chunks, rays, origin, rules, changed); });
    EXPECT_EQ(updates, serial_updates) << threads << " thread(s)";
    EXPECT_TRUE(sameVoxels(carved, serial)) << threads << " thread(s)";
    EXPECT_EQ(changed, expected_changed) << threads << " thread(s)";
    EXPECT_FALSE(sameVoxels(carved, start));
  }
}

TEST(FineFreeSpace, ASegmentWritesOnlyItsOwnBlock) {
  std::vector<BlockIndex> refined, again;
  SemanticMap level = refinedLevel(refined);
  const SemanticMap start = refinedLevel(again);
  const Eigen::Vector3d origin(-1.0, 0.2, 0.2);
  WorldRay ray;
  ray.dir = Eigen::Vector3d::UnitX();
  ray.range = 3.0;
  ray.p = origin + ray.range * ray.dir;
  // The whole ray as block 0's segment: only block 0's voxels (x < 0.425 m) may change.
  const FreeSegment s{0, 0, 0.0, 2.0, 0.1f, 1.0f};
  EXPECT_EQ(carveSegment(*level.find(refined[0]), refined[0], kFineVoxel, kOffset, origin, ray, s, FusionParams{}), 8);
  for (std::size_t b = 1; b < refined.size(); ++b)
    EXPECT_EQ(std::memcmp(level.find(refined[b])->voxels.data(), start.find(refined[b])->voxels.data(), sizeof(SemanticMap::Block::voxels)), 0);
}
