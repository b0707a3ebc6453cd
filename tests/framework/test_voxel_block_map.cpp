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
