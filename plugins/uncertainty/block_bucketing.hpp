#pragma once
// A scan's points grouped by the map block their voxel lies in, in parallel.
#include <climits>
#include <cstdint>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "block_stats.hpp"

namespace semesh::unc {

/// Groups point indices by block, each group in scan order. The scan is cut into fixed
/// chunks (so that the result does not depend on the thread count); each chunk finds its
/// points' blocks in a table of its own, in parallel; one serial pass over the chunks'
/// distinct blocks (a few thousand, not one per point) numbers the groups in order of
/// first appearance; then the chunks scatter their points into place, in parallel.
/// A serial pass over every point was a third of the fold's time.
class BlockBucketing {
 public:
  static constexpr std::size_t kChunk = 8192;
  /// A point without a voxel (no return): left out of every group.
  static inline const VoxelIndex kNoVoxel{INT32_MIN, INT32_MIN, INT32_MIN};

  std::vector<BlockIndex> blocks;    ///< group -> block
  std::vector<std::uint32_t> start;  ///< group -> first position in `order` (one more entry)
  std::vector<std::uint32_t> order;  ///< point indices, group after group

  /// Groups points 0..n-1; voxelOf(k) gives point k's voxel (kNoVoxel: none) and is
  /// called once per point, in parallel; voxel_of receives them.
  template <typename VoxelOf>
  void build(std::size_t n, VoxelOf&& voxelOf, std::vector<VoxelIndex>& voxel_of, tbb::task_arena& arena) {
    const std::size_t chunks = (n + kChunk - 1) / kChunk;
    if (chunks_.size() < chunks) chunks_.resize(chunks);
    local_of_.resize(n);
    voxel_of.resize(n);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
        Chunk& ch = chunks_[c];
        ch.table.clear();
        ch.blocks.clear();
        ch.counts.clear();
        BlockIndex current(INT32_MIN, INT32_MIN, INT32_MIN);
        std::uint32_t local = 0;
        for (std::size_t k = c * kChunk, end = std::min(n, (c + 1) * kChunk); k < end; ++k) {
          voxel_of[k] = voxelOf(k);
          if (voxel_of[k].x() == INT32_MIN) {
            local_of_[k] = kNone;
            continue;
          }
          const BlockIndex b = SemanticMap::blockOf(voxel_of[k]);
          if (b != current || ch.blocks.empty()) {  // consecutive returns mostly share a block
            bool fresh = false;
            local = ch.table.findOrAdd(b, static_cast<std::uint32_t>(ch.blocks.size()), fresh);
            if (fresh) {
              ch.blocks.push_back(b);
              ch.counts.push_back(0);
            }
            current = b;
          }
          local_of_[k] = local;
          ++ch.counts[local];
        }
      });
    });
    table_.clear();
    blocks.clear();
    start.assign(1, 0);
    for (std::size_t c = 0; c < chunks; ++c) {
      Chunk& ch = chunks_[c];
      ch.group.resize(ch.blocks.size());
      for (std::size_t l = 0; l < ch.blocks.size(); ++l) {
        bool fresh = false;
        const std::uint32_t g = table_.findOrAdd(ch.blocks[l], static_cast<std::uint32_t>(blocks.size()), fresh);
        if (fresh) {
          blocks.push_back(ch.blocks[l]);
          start.push_back(0);
        }
        ch.group[l] = g;
        start[g + 1] += ch.counts[l];
      }
    }
    for (std::size_t g = 1; g < start.size(); ++g) start[g] += start[g - 1];
    // Each chunk's first position in each of its groups: chunks in scan order, so that
    // every group stays in scan order.
    fill_.assign(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < chunks; ++c) {
      Chunk& ch = chunks_[c];
      ch.next.resize(ch.blocks.size());
      for (std::size_t l = 0; l < ch.blocks.size(); ++l) {
        ch.next[l] = fill_[ch.group[l]];
        fill_[ch.group[l]] += ch.counts[l];
      }
    }
    order.resize(start.back());
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
        Chunk& ch = chunks_[c];
        for (std::size_t k = c * kChunk, end = std::min(n, (c + 1) * kChunk); k < end; ++k)
          if (local_of_[k] != kNone) order[ch.next[local_of_[k]]++] = static_cast<std::uint32_t>(k);
      });
    });
  }

 private:
  struct Chunk {
    ScanBlockBuckets table;
    std::vector<BlockIndex> blocks;
    std::vector<std::uint32_t> counts, group, next;
  };
  static constexpr std::uint32_t kNone = UINT32_MAX;
  std::vector<Chunk> chunks_;
  std::vector<std::uint32_t> local_of_, fill_;
  ScanBlockBuckets table_;
};

}  // namespace semesh::unc
