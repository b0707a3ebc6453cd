#pragma once
// Point statistics kept per map block: one dense array of per-voxel sums for each block
// points fell in, found once per run of points in the same block (consecutive returns
// mostly are) and read for a whole block's neighbourhood at scoring time. A table keyed
// by voxel had one cache miss per point and seven per scored voxel.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "evidence.hpp"
#include "semesh/spatial_key.hpp"

namespace semesh::unc {

/// The statistics of one block's voxels, which of them points fell in since the last
/// scoring, and in how many scans. Only voxels that points fell in have statistics (a
/// surface crosses a block in a sheet, a fifth of its voxels or less), packed in the order
/// they were first hit: a dense 512-entry array per block was 88 MiB on the bench hall,
/// and zeroing it a fifth of the folding time.
struct BlockStats {
  static constexpr int kVoxels = SemanticMap::Block::kVoxels;
  std::array<std::uint16_t, kVoxels> slot{};  ///< 1 + the voxel's index in `entries`; 0: no points yet
  std::vector<PointStats> entries;
  std::array<std::uint64_t, kVoxels / 64> hit_bits{};
  /// Voxels hit but not scored at their last visit because no output reads their scores
  /// (see UncertaintyStage::carriesScores): their scans_hit wait for the next visit.
  std::array<std::uint64_t, kVoxels / 64> deferred_bits{};
  std::array<std::uint8_t, kVoxels> scans_hit{};  ///< since the last scoring, at most 255

  /// The voxel's statistics (all zero when no point fell in it).
  const PointStats& at(int i) const {
    static const PointStats kNone{};
    const std::uint16_t s = slot[static_cast<std::size_t>(i)];
    return s ? entries[s - 1u] : kNone;
  }
  /// The voxel's statistics, created empty when absent (references to others may move).
  PointStats& touch(int i) {
    std::uint16_t& s = slot[static_cast<std::size_t>(i)];
    if (!s) {
      entries.emplace_back();
      s = static_cast<std::uint16_t>(entries.size());
    }
    return entries[s - 1u];
  }
  /// Where the voxel's statistics are, for a prefetch (nullptr: none yet).
  const PointStats* find(int i) const {
    const std::uint16_t s = slot[static_cast<std::size_t>(i)];
    return s ? &entries[s - 1u] : nullptr;
  }
  std::size_t bytes() const { return sizeof(BlockStats) + entries.capacity() * sizeof(PointStats); }

  void markHit(int i) { hit_bits[static_cast<std::size_t>(i / 64)] |= 1ull << (i % 64); }
  bool hit(int i) const { return (hit_bits[static_cast<std::size_t>(i / 64)] >> (i % 64)) & 1u; }
  /// To visit when the block is scored: hit since, or deferred at, the last scoring.
  bool due(int i) const { return ((hit_bits[static_cast<std::size_t>(i / 64)] | deferred_bits[static_cast<std::size_t>(i / 64)]) >> (i % 64)) & 1u; }
  void setDeferred(int i, bool on) {
    std::uint64_t& w = deferred_bits[static_cast<std::size_t>(i / 64)];
    const std::uint64_t m = 1ull << (i % 64);
    w = on ? (w | m) : (w & ~m);
  }
  bool anyDeferred() const {
    for (std::uint64_t w : deferred_bits)
      if (w) return true;
    return false;
  }
};

/// Block index -> statistics, entries inline in the flat spatial table: the table is a
/// few hundred KB and stays in cache, where a node-based map missed on every lookup.
class BlockStatsTable {
 public:
  struct Entry {
    BlockStats* stats = nullptr;
    bool listed = false;    ///< in the list of blocks to score
    bool deferred = false;  ///< in the list of blocks that may hold deferred voxels
  };
  /// The block's entry, with empty statistics created when absent. Valid until the next at().
  Entry& at(const BlockIndex& b) {
    return table_.findOrInsert(spatialKey(b), [&] {
      owned_.push_back(std::make_unique<BlockStats>());
      return Entry{owned_.back().get(), false, false};
    });
  }
  /// The block's entry, or nullptr (safe from several threads while nothing is added).
  Entry* find(const BlockIndex& b) { return table_.find(spatialKey(b)); }
  std::size_t size() const { return table_.size(); }
  std::size_t bytes() const {
    std::size_t total = table_.bytes();
    for (const auto& s : owned_) total += s->bytes();
    return total;
  }

 private:
  FlatKeyTable<Entry> table_{8192, 50};
  std::vector<std::unique_ptr<BlockStats>> owned_;
};

}  // namespace semesh::unc
