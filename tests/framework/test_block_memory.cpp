#include <algorithm>
#include <cstdint>
#include <cstring>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "semesh/block_memory.hpp"
#include "semesh/voxel_block_map.hpp"

using namespace semesh;

TEST(BlockMemory, BlocksAreDistinctAlignedAndReusedAfterRelease) {
  constexpr std::size_t kBytes = sizeof(SemanticMap::Block);  // 16 396: not a round size
  std::vector<void*> blocks;
  for (int i = 0; i < 300; ++i) {  // more than one 2 MiB chunk holds
    void* m = allocateBlockMemory(kBytes);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(m) % 64, 0u) << "block " << i;
    std::memset(m, 0xAB, kBytes);  // writable over its whole size
    blocks.push_back(m);
  }
  std::vector<void*> sorted = blocks;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 1; i < sorted.size(); ++i)
    EXPECT_GE(static_cast<char*>(sorted[i]) - static_cast<char*>(sorted[i - 1]), static_cast<std::ptrdiff_t>(kBytes));
  EXPECT_GE(blockMemoryReserved(), 2 * (std::size_t{2} << 20));

  const std::size_t reserved = blockMemoryReserved();
  void* released = blocks.back();
  blocks.pop_back();
  releaseBlockMemory(released, kBytes);
  void* again = allocateBlockMemory(kBytes);
  EXPECT_EQ(again, released) << "a released block is handed out again before a new one is carved";
  EXPECT_EQ(blockMemoryReserved(), reserved);
  blocks.push_back(again);
  const std::size_t in_use = blockMemoryInUse();
  for (void* m : blocks) releaseBlockMemory(m, kBytes);
  EXPECT_EQ(blockMemoryInUse(), in_use - 300 * ((kBytes + 63) / 64 * 64));
}

TEST(BlockMemory, LargeSizesComeFromTheHeap) {
  const std::size_t reserved = blockMemoryReserved();
  void* big = allocateBlockMemory(std::size_t{1} << 20);
  std::memset(big, 1, std::size_t{1} << 20);
  releaseBlockMemory(big, std::size_t{1} << 20);
  EXPECT_EQ(blockMemoryReserved(), reserved);
  releaseBlockMemory(nullptr, 64);  // like delete of nullptr: nothing
}

TEST(BlockMemory, ThreadsNeverReceiveTheSameBlock) {
  constexpr int kThreads = 4, kPerThread = 400;
  constexpr std::size_t kBytes = 4096 + 12;
  std::vector<std::vector<void*>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        void* m = allocateBlockMemory(kBytes);
        std::memset(m, t, kBytes);
        got[static_cast<std::size_t>(t)].push_back(m);
        if (i % 3 == 0) {  // churn: give some back at once
          releaseBlockMemory(got[static_cast<std::size_t>(t)].back(), kBytes);
          got[static_cast<std::size_t>(t)].pop_back();
        }
      }
    });
  for (auto& th : threads) th.join();
  std::set<void*> all;
  std::size_t total = 0;
  for (int t = 0; t < kThreads; ++t) {
    for (void* m : got[static_cast<std::size_t>(t)]) {
      // Each block still holds its thread's bytes: nobody else wrote over it.
      EXPECT_EQ(*static_cast<unsigned char*>(m), static_cast<unsigned char>(t));
      all.insert(m);
    }
    total += got[static_cast<std::size_t>(t)].size();
  }
  EXPECT_EQ(all.size(), total);
  for (auto& v : got)
    for (void* m : v) releaseBlockMemory(m, kBytes);
}

TEST(BlockMemory, MapBlocksUseIt) {
  const std::size_t before = blockMemoryInUse();
  const std::size_t slot = (sizeof(SemanticMap::Block) + 63) / 64 * 64;
  {
    SemanticMap map(0.1);
    for (int i = 0; i < 200; ++i) map.allocate(BlockIndex(i, 0, 0));
    EXPECT_EQ(blockMemoryInUse(), before + 200 * slot);
    // Value-initialised as before: a new block's voxels are unobserved.
    const auto* b = map.find(BlockIndex(7, 0, 0));
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->voxels[100].weight, 0.0f);
    EXPECT_EQ(b->voxels[100].label, 0xFFFF);
  }
  // The map's blocks went back to the pool: a second map of the same size takes no more.
  EXPECT_EQ(blockMemoryInUse(), before);
  const std::size_t after_first = blockMemoryReserved();
  SemanticMap again(0.1);
  for (int i = 0; i < 200; ++i) again.allocate(BlockIndex(0, i, 0));
  EXPECT_EQ(blockMemoryReserved(), after_first);
}
