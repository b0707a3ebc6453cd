#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "semesh/voxel_block_map.hpp"

using namespace semesh;

TEST(VoxelBlockMap, IndexingHandlesNegativeCoordinates) {
  SemanticMap map(0.1);
  EXPECT_EQ(map.voxelIndexOf(Eigen::Vector3d(0.05, -0.05, 0.15)), VoxelIndex(0, -1, 1));
  EXPECT_EQ(SemanticMap::blockOf(VoxelIndex(-1, 7, 8)), BlockIndex(-1, 0, 1));
  EXPECT_EQ(SemanticMap::localOf(VoxelIndex(-1, 7, 8)), Eigen::Vector3i(7, 7, 0));
  EXPECT_EQ(SemanticMap::blockOf(VoxelIndex(-8, -9, 0)), BlockIndex(-1, -2, 0));
  EXPECT_EQ(SemanticMap::localOf(VoxelIndex(-8, -9, 0)), Eigen::Vector3i(0, 7, 0));
  const Eigen::Vector3d c = map.voxelCenter(VoxelIndex(0, -1, 1));
  EXPECT_NEAR(c.x(), 0.05, 1e-12);
  EXPECT_NEAR(c.y(), -0.05, 1e-12);
}

TEST(VoxelBlockMap, AllocatesBlocksOnDemandAndFindsVoxels) {
  SemanticMap map(0.2);
  EXPECT_EQ(map.voxel(VoxelIndex(3, 3, 3)), nullptr);
  map.voxelAllocating(VoxelIndex(3, 3, 3)).sdf = 0.25f;
  map.voxelAllocating(VoxelIndex(-3, 3, 3)).sdf = -0.5f;
  EXPECT_EQ(map.blockCount(), 2u);
  EXPECT_EQ(map.voxelCount(), 2u * 512u);
  ASSERT_NE(map.voxel(VoxelIndex(3, 3, 3)), nullptr);
  EXPECT_FLOAT_EQ(map.voxel(VoxelIndex(3, 3, 3))->sdf, 0.25f);
  EXPECT_FLOAT_EQ(map.voxel(VoxelIndex(-3, 3, 3))->sdf, -0.5f);
  EXPECT_FLOAT_EQ(map.voxel(VoxelIndex(4, 3, 3))->weight, 0.0f);  // same block, untouched
  std::size_t visited = 0;
  map.forEachBlock([&](const SemanticMap::Block&) { ++visited; });
  EXPECT_EQ(visited, 2u);
}

TEST(VoxelBlockMap, FlatTableAgreesWithAReferenceSetUnderInsertAndErase) {
  // Random inserts and erases (with growth and backward-shift deletion) against std::set.
  SemanticMap map(0.1);
  std::set<std::tuple<int, int, int>> ref;
  std::uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((state >> 33) % 41) - 20;
  };
  for (int step = 0; step < 20000; ++step) {
    const BlockIndex b(next(), next(), next() / 4);
    if (step % 3 == 2) {
      map.erase(b);
      ref.erase({b.x(), b.y(), b.z()});
    } else {
      map.allocate(b).voxels[0].sdf = static_cast<float>(b.x());
      ref.insert({b.x(), b.y(), b.z()});
    }
  }
  ASSERT_EQ(map.blockCount(), ref.size());
  for (const auto& [x, y, z] : ref) {
    const SemanticMap::Block* blk = map.find(BlockIndex(x, y, z));
    ASSERT_NE(blk, nullptr);
    EXPECT_EQ(blk->index, BlockIndex(x, y, z));
    EXPECT_FLOAT_EQ(blk->voxels[0].sdf, static_cast<float>(x));
  }
  std::size_t visited = 0;
  map.forEachBlock([&](const SemanticMap::Block& blk) {
    ++visited;
    EXPECT_TRUE(ref.count({blk.index.x(), blk.index.y(), blk.index.z()}));
  });
  EXPECT_EQ(visited, ref.size());
  EXPECT_EQ(map.find(BlockIndex(1000, 1000, 1000)), nullptr);
}
