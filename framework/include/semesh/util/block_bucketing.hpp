#pragma once
// A scan's points grouped by the map block their voxel lies in, in parallel and
// deterministically (the same groups in the same order whatever the thread count).
#include <algorithm>
#include <climits>
#include <cstdint>
#include <vector>

#include <tbb/parallel_for.h>

#include "semesh/voxel_block_map.hpp"

namespace semesh {

/// Which bucket each block seen in the current scan has. Not a FlatKeyTable: it is emptied
/// once per scan and chunk, in O(1) (slots carry the scan's generation), where clearing a
/// slot array each time would cost more than the lookups.
class ScanBlockBuckets {
 public:
  /// Forgets every entry.
  void clear() {
    if (++generation_ == 0) {  // wrapped: really clear once every 2^32 scans
      for (Slot& s : slots_) s.generation = 0;
      generation_ = 1;
    }
    size_ = 0;
  }
  /// The bucket of block b; `fresh` tells whether it was just given `next_bucket`.
  std::uint32_t findOrAdd(const BlockIndex& b, std::uint32_t next_bucket, bool& fresh) {
    if ((size_ + 1) * 2 > slots_.size()) grow();
    const std::uint64_t k = key(b);
    std::size_t i = static_cast<std::size_t>(mixBits(k)) & mask_;
    while (slots_[i].generation == generation_) {
      if (slots_[i].key == k) {
        fresh = false;
        return slots_[i].bucket;
      }
      i = (i + 1) & mask_;
    }
    slots_[i] = Slot{k, next_bucket, generation_};
    ++size_;
    fresh = true;
    return next_bucket;
  }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t bucket = 0, generation = 0;
  };
  static std::uint64_t key(const BlockIndex& b) { return spatialKey(b); }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(old.empty() ? 4096 : old.size() * 2, Slot{});
    mask_ = slots_.size() - 1;
    size_ = 0;
    for (const Slot& s : old)
      if (s.generation == generation_) {
        std::size_t i = static_cast<std::size_t>(mixBits(s.key)) & mask_;
        while (slots_[i].generation == generation_) i = (i + 1) & mask_;
        slots_[i] = s;
        ++size_;
      }
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, size_ = 0;
  std::uint32_t generation_ = 1;
};

/// Groups a scan's (or several scans') points by block, each group in scan order, and
/// lays out one item per point group after group. The points are cut into fixed chunks
/// (so that the result does not depend on the thread count); each chunk finds its points'
/// blocks in a table of its own, in parallel; one serial pass over the chunks' distinct
/// blocks (thousands, not one per point) numbers the groups in order of first appearance;
/// then the chunks write their points' items into place, in parallel. Items are laid out
/// rather than indices because reading the points through indices in group order missed
/// the cache on nearly every point (a group's points are spread over all the scans).
/// Runs in the calling thread's task arena. Used by the integrator (hit blocks) and the
/// uncertainty stage (point statistics), where a serial pass over every point would be
/// the longest part of the work.
class BlockBucketing {
 public:
  static constexpr std::size_t kChunk = 8192;
  /// A point without a voxel (no return): left out of every group.
  static inline const VoxelIndex kNoVoxel{INT32_MIN, INT32_MIN, INT32_MIN};

  std::vector<BlockIndex> blocks;    ///< group -> block
  std::vector<std::uint32_t> start;  ///< group -> first position in the items (one more entry)

  /// Groups points 0..n-1 into `items`: voxelOf(k) gives point k's voxel (kNoVoxel: none)
  /// and itemOf(k, voxel) its item; each is called once per point, in parallel.
  template <typename Item, typename VoxelOf, typename ItemOf>
  void build(std::size_t n, VoxelOf&& voxelOf, ItemOf&& itemOf, std::vector<Item>& items) {
    const std::size_t chunks = (n + kChunk - 1) / kChunk;
    if (chunks_.size() < chunks) chunks_.resize(chunks);
    local_of_.resize(n);
    voxel_of_.resize(n);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
        Chunk& ch = chunks_[c];
        ch.table.clear();
        ch.blocks.clear();
        ch.counts.clear();
        // The last few blocks seen: returns along a ring stay in a block for a while and
        // noise flips them across its faces, so most points need no table lookup.
        constexpr int kRecent = 4;
        std::uint64_t recent_key[kRecent];
        std::uint32_t recent_local[kRecent];
        int recent_count = 0, recent_next = 0;
        for (std::size_t k = c * kChunk, end = std::min(n, (c + 1) * kChunk); k < end; ++k) {
          const VoxelIndex v = voxelOf(k);
          voxel_of_[k] = v;
          if (v.x() == INT32_MIN) {
            local_of_[k] = kNone;
            continue;
          }
          const BlockIndex b = SemanticMap::blockOf(v);
          const std::uint64_t key = spatialKey(b);
          int r = 0;
          while (r < recent_count && recent_key[r] != key) ++r;
          std::uint32_t local;
          if (r < recent_count) {
            local = recent_local[r];
          } else {
            bool fresh = false;
            local = ch.table.findOrAdd(b, static_cast<std::uint32_t>(ch.blocks.size()), fresh);
            if (fresh) {
              ch.blocks.push_back(b);
              ch.counts.push_back(0);
            }
            recent_key[recent_next] = key;
            recent_local[recent_next] = local;
            recent_next = (recent_next + 1) % kRecent;
            recent_count = std::min(recent_count + 1, kRecent);
          }
          local_of_[k] = local;
          ++ch.counts[local];
        }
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
    items.resize(start.back());
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
        Chunk& ch = chunks_[c];
        for (std::size_t k = c * kChunk, end = std::min(n, (c + 1) * kChunk); k < end; ++k)
          if (local_of_[k] != kNone) items[ch.next[local_of_[k]]++] = itemOf(k, voxel_of_[k]);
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
  std::vector<VoxelIndex> voxel_of_;
  ScanBlockBuckets table_;
};

}  // namespace semesh
