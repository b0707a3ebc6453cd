// The finer level's rays fused into refined blocks side by side (fine_rays.hpp): the same
// voxels, bit for bit, as fusing each ray's crossings one ray after another, for one thread
// and for two, and the changed coarse blocks are those whose fine voxels moved; a band cut
// into blocks fuses the voxels a whole band's walk would, each once.
#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "fine_rays.hpp"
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

/// The ray's parts inside each block's box up to the end of its band, in block order.
std::vector<BlockCrossing> crossingsOf(const WorldRay& ray, std::uint32_t id, const Eigen::Vector3d& origin, const std::vector<BlockIndex>& refined) {
  std::vector<BlockCrossing> out;
  const double edge = SemanticMap::kBlockEdge * kFineVoxel;
  for (std::uint32_t b = 0; b < refined.size(); ++b) {
    const Eigen::Vector3d lo = refined[b].cast<double>() * edge + Eigen::Vector3d::Constant(kOffset);
    double a = 0, z = ray.range + ray.mu;
    for (int k = 0; k < 3; ++k) {
      double ta = (lo[k] - origin[k]) / ray.dir[k], tb = (lo[k] + edge - origin[k]) / ray.dir[k];
      if (ta > tb) std::swap(ta, tb);
      a = std::max(a, ta);
      z = std::min(z, tb);
    }
    if (a < z) out.push_back({b, id, a, z});
  }
  return out;
}

WorldRay rayTo(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, float mu, float behind, float weight) {
  WorldRay ray;
  ray.dir = (target - origin).normalized();
  ray.range = (target - origin).norm();
  ray.p = origin + ray.range * ray.dir;
  ray.mu = mu;
  ray.behind = behind;
  ray.weight = weight;
  return ray;
}

}  // namespace

TEST(FineRays, BlocksSideBySideFuseAsOneRayAfterAnother) {
  std::vector<BlockIndex> refined, again;
  const SemanticMap start = refinedLevel(refined);  // (maps do not copy: each run makes its own)
  const Eigen::Vector3d origin(-1.3, 0.31, 0.17);
  FusionParams rules, without_drop_off;
  rules.epsilon = without_drop_off.epsilon = kFineVoxel;
  without_drop_off.drop_off = false;

  // Rays through the blocks, half of them ending inside them, with truncations and weights
  // of their own, so that the order each voxel takes them in shows in its bits.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> across(0.03, 0.77), height(0.03, 0.37), unit(0, 1);
  std::vector<WorldRay> rays;
  std::vector<std::vector<BlockCrossing>> chunks(1);
  for (std::uint32_t i = 0; i < 3000; ++i) {
    const Eigen::Vector3d target(i % 2 ? 1.8 : 0.1 + 0.3 * unit(rng), across(rng), height(rng));
    const float mu = static_cast<float>(0.08 + 0.2 * unit(rng));
    WorldRay ray = rayTo(origin, target, mu, i % 3 ? mu : 0.1f, static_cast<float>(0.3 + 2.0 * unit(rng)));
    ray.drop_off = i % 5 != 0;
    rays.push_back(ray);
    if (chunks.back().size() > 50) chunks.emplace_back();  // chunks of whole rays, as FineLevel gathers them
    for (const BlockCrossing& c : crossingsOf(ray, i, origin, refined)) chunks.back().push_back(c);
  }

  // The serial fusion: each ray's crossings, one ray after another.
  SemanticMap serial = refinedLevel(again);
  FineUpdates serial_updates;
  std::vector<std::int64_t> per_block(refined.size(), 0);
  for (const auto& chunk : chunks)
    for (const BlockCrossing& c : chunk) {
      FineUpdates u;
      fuseCrossing(*serial.find(refined[c.block]), refined[c.block], kFineVoxel, kOffset, origin, rays[c.ray], c, rules, without_drop_off, u);
      serial_updates.free_space += u.free_space;
      serial_updates.bands += u.bands;
      per_block[c.block] += u.free_space + u.bands;
    }
  ASSERT_GT(serial_updates.free_space, 5000);
  ASSERT_GT(serial_updates.bands, 5000);
  BlockIndexSet expected_changed;
  for (std::size_t b = 0; b < refined.size(); ++b)
    if (per_block[b]) expected_changed.insert(coarseOfFineBlock(refined[b]));
  EXPECT_EQ(expected_changed.size(), 2u) << "six fine blocks lie in two coarse ones";

  for (const int threads : {1, 2}) {
    SemanticMap fused = refinedLevel(again);
    BlockIndexSet changed;
    FineUpdates updates;
    tbb::task_arena(threads).execute(
        [&] { updates = fuseCrossings(fused, refined, chunks, rays, origin, rules, without_drop_off, changed); });
    EXPECT_EQ(updates.free_space, serial_updates.free_space) << threads << " thread(s)";
    EXPECT_EQ(updates.bands, serial_updates.bands) << threads << " thread(s)";
    EXPECT_TRUE(sameVoxels(fused, serial)) << threads << " thread(s)";
    EXPECT_EQ(changed, expected_changed) << threads << " thread(s)";
    EXPECT_FALSE(sameVoxels(fused, start));
  }
}

TEST(FineRays, ABandCutIntoBlocksFusesTheVoxelsItPassesThroughOnce) {
  // Independently of the walk: a voxel is in the band when the segment [r - mu, r + mu]
  // passes through its cube (a slab test) and its centre's phi lies in [-behind, mu]; then
  // it takes exactly one observation, fuse() with that phi.
  std::vector<BlockIndex> refined, again;
  const Eigen::Vector3d origin(-1.0, 0.13, 0.21);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> across(0.05, 0.75), height(0.05, 0.35), along(0.1, 0.7);
  FusionParams rules;
  rules.epsilon = kFineVoxel;
  const double edge = SemanticMap::kBlockEdge * kFineVoxel;
  int fused_voxels = 0;
  for (int trial = 0; trial < 40; ++trial) {
    refined.clear();
    again.clear();
    SemanticMap level = refinedLevel(refined);
    const SemanticMap untouched = refinedLevel(again);
    const WorldRay ray = rayTo(origin, Eigen::Vector3d(along(rng), across(rng), height(rng)), 0.17f, trial % 2 ? 0.17f : 0.1f, 1.0f);
    FineUpdates updates;
    for (const BlockCrossing& c : crossingsOf(ray, 0, origin, refined)) {
      const std::int64_t before = updates.bands;
      updates.bands += fuseBandInBlock(*level.find(refined[c.block]), refined[c.block], kFineVoxel, kOffset, origin, ray, c.t_in, c.t_out, rules);
      ASSERT_GE(updates.bands, before);
    }
    std::int64_t expected = 0;
    for (const BlockIndex& b : refined)
      for (int z = 0; z < SemanticMap::kBlockEdge; ++z)
        for (int y = 0; y < SemanticMap::kBlockEdge; ++y)
          for (int x = 0; x < SemanticMap::kBlockEdge; ++x) {
            const Eigen::Vector3d lo = (b.cast<double>() * edge + Eigen::Vector3d(x, y, z) * kFineVoxel).array() + kOffset;
            double a = ray.range - ray.mu, e = ray.range + ray.mu;
            for (int k = 0; k < 3; ++k) {
              double ta = (lo[k] - origin[k]) / ray.dir[k], tb = (lo[k] + kFineVoxel - origin[k]) / ray.dir[k];
              if (ta > tb) std::swap(ta, tb);
              a = std::max(a, ta);
              e = std::min(e, tb);
            }
            const double phi = (ray.p - (lo.array() + 0.5 * kFineVoxel).matrix()).dot(ray.dir);
            SemanticVoxel want = untouched.find(b)->at(x, y, z);
            // Cubes the segment only touches (within rounding) may go either way.
            const bool inside = e - a > 1e-9, touching = e - a > -1e-9;
            const bool in_band = phi <= ray.mu && phi >= -ray.behind;
            const SemanticVoxel& got = level.find(b)->at(x, y, z);
            if (touching && !inside && in_band && got.weight != want.weight) {
              ++expected;
              continue;
            }
            if (inside && in_band) {
              fuse(want.sdf, want.weight, phi, ray.weight, ray.mu, rules);
              ++expected;
            }
            EXPECT_FLOAT_EQ(got.sdf, want.sdf) << "trial " << trial << " block " << b.transpose() << " voxel " << x << " " << y << " " << z;
            EXPECT_FLOAT_EQ(got.weight, want.weight) << "trial " << trial;
          }
    EXPECT_EQ(updates.bands, expected) << "trial " << trial;
    fused_voxels += static_cast<int>(expected);
  }
  EXPECT_GT(fused_voxels, 200);
}

TEST(FineRays, ACrossingWritesOnlyItsOwnBlock) {
  std::vector<BlockIndex> refined, again;
  SemanticMap level = refinedLevel(refined);
  const SemanticMap start = refinedLevel(again);
  const Eigen::Vector3d origin(-1.0, 0.2, 0.2);
  const WorldRay ray = rayTo(origin, origin + 3.0 * Eigen::Vector3d::UnitX(), 0.1f, 0.1f, 1.0f);
  // The whole ray as block 0's segment: only block 0's voxels (x < 0.425 m) may change.
  EXPECT_EQ(carveFreeSpace(*level.find(refined[0]), refined[0], kFineVoxel, kOffset, origin, ray, 0.0, 2.0, FusionParams{}), 8);
  const WorldRay short_ray = rayTo(origin, origin + 1.2 * Eigen::Vector3d::UnitX(), 0.3f, 0.3f, 1.0f);
  EXPECT_GT(fuseBandInBlock(*level.find(refined[0]), refined[0], kFineVoxel, kOffset, origin, short_ray, 0.0, 2.0, FusionParams{}), 0);
  for (std::size_t b = 1; b < refined.size(); ++b)
    EXPECT_EQ(std::memcmp(level.find(refined[b])->voxels.data(), start.find(refined[b])->voxels.data(), sizeof(SemanticMap::Block::voxels)), 0);
}
