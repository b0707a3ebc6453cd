#pragma once
// The sparse voxel-block map shared by integrators, meshers, uncertainty and exporters:
// a hash map from block index to blocks of kBlockEdge^3 voxels, allocated on demand.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "semesh/spatial_key.hpp"

namespace semesh {

using BlockIndex = Eigen::Vector3i;
using VoxelIndex = Eigen::Vector3i;  ///< global voxel coordinates

struct BlockIndexHash {
  std::size_t operator()(const Eigen::Vector3i& i) const noexcept {
    // The usual spatial hash (Teschner et al.): large primes, xor-folded.
    return static_cast<std::size_t>(i.x()) * 73856093u ^ static_cast<std::size_t>(i.y()) * 19349669u ^
           static_cast<std::size_t>(i.z()) * 83492791u;
  }
};

using BlockIndexSet = std::unordered_set<BlockIndex, BlockIndexHash>;

/// Number of top-K label histogram slots per voxel.
constexpr int kLabelSlots = 4;

/// The voxel payload of the semantic TSDF: signed distance, weight, a fixed top-K label
/// histogram (any label space: labels are ids, not array positions), and uncertainty, in
/// 32 bytes. Histogram counts are fixed point (kHistScale per unit of confidence; when one
/// would overflow, all are halved, which keeps their ratios); uncertainty scores are
/// fixed point in [0, 1] (kScoreScale).
struct SemanticVoxel {
  static constexpr float kHistScale = 1024.0f;
  static constexpr float kScoreScale = 65535.0f;
  float sdf = 0.0f;
  float weight = 0.0f;
  std::uint16_t label = 0xFFFF;  ///< argmax of the histogram; 0xFFFF = none
  std::uint16_t instance = 0;    ///< map instance id, 0 = none
  std::array<std::uint16_t, kLabelSlots> hist_label{{0xFFFF, 0xFFFF, 0xFFFF, 0xFFFF}};
  std::array<std::uint16_t, kLabelSlots> hist_count{{0, 0, 0, 0}};
  std::uint16_t s_sem = 0;   ///< semantic uncertainty * kScoreScale
  std::uint16_t s_geom = 0;  ///< geometric uncertainty * kScoreScale

  float count(int slot) const { return hist_count[static_cast<std::size_t>(slot)] / kHistScale; }
  float semanticScore() const { return s_sem / kScoreScale; }
  float geometricScore() const { return s_geom / kScoreScale; }
};
static_assert(sizeof(SemanticVoxel) == 32, "the semantic voxel is meant to fit 32 bytes");

template <typename VoxelT, int kEdge = 8>
struct VoxelBlock {
  static constexpr int kBlockEdge = kEdge;
  static constexpr int kVoxels = kEdge * kEdge * kEdge;
  BlockIndex index = BlockIndex::Zero();
  std::array<VoxelT, kVoxels> voxels{};

  static int linear(int x, int y, int z) { return x + kEdge * (y + kEdge * z); }
  VoxelT& at(int x, int y, int z) { return voxels[linear(x, y, z)]; }
  const VoxelT& at(int x, int y, int z) const { return voxels[linear(x, y, z)]; }
};

/// Block index -> owned block, in the one spatial table (spatial_key.hpp): lookups are on
/// the integrator's and mesher's critical path, where a node-based map costs a pointer
/// chase (usually a cache miss) each.
template <typename BlockT>
class FlatBlockTable {
 public:
  static std::uint64_t pack(const BlockIndex& b) { return spatialKey(b); }
  std::size_t size() const { return table_.size(); }
  BlockT* find(const BlockIndex& b) const {
    const auto* slot = table_.find(pack(b));
    return slot ? slot->get() : nullptr;
  }
  /// The block at b, created (value-initialised, index set) when absent.
  BlockT& findOrCreate(const BlockIndex& b) {
    return *table_.findOrInsert(pack(b), [&] {
      auto block = std::make_unique<BlockT>();
      block->index = b;
      return block;
    });
  }
  /// Takes a block made elsewhere (its index set, none at that index yet): blocks can be
  /// made, and their memory zeroed, in parallel, and only entered here one by one.
  BlockT& adopt(std::unique_ptr<BlockT> block) {
    const std::uint64_t key = pack(block->index);
    return *table_.insertNew(key, std::move(block));
  }
  void erase(const BlockIndex& b) { table_.erase(pack(b)); }
  void clear() { table_.clear(); }
  template <typename Fn>
  void forEach(Fn&& fn) const {
    table_.forEach([&](std::uint64_t, const std::unique_ptr<BlockT>& block) { fn(*block); });
  }

 private:
  FlatKeyTable<std::unique_ptr<BlockT>> table_{1024, 75};
};

template <typename VoxelT, int kEdge = 8>
class VoxelBlockMap {
 public:
  using Block = VoxelBlock<VoxelT, kEdge>;
  static constexpr int kBlockEdge = kEdge;

  /// `grid_offset` [m] moves the lattice: voxel i spans [i, i+1) * voxel_size + grid_offset.
  explicit VoxelBlockMap(double voxel_size, double grid_offset = 0.0)
      : voxel_size_(voxel_size), inv_voxel_size_(1.0 / voxel_size), grid_offset_(grid_offset) {}

  double voxelSize() const { return voxel_size_; }
  double blockSize() const { return voxel_size_ * kEdge; }
  std::size_t blockCount() const { return blocks_.size(); }
  std::size_t voxelCount() const { return blocks_.size() * Block::kVoxels; }
  std::size_t bytesPerBlock() const { return sizeof(Block); }

  double gridOffset() const { return grid_offset_; }

  /// Global index of the voxel containing point p (voxel i spans [i, i+1) * voxel_size,
  /// plus the grid offset).
  VoxelIndex voxelIndexOf(const Eigen::Vector3d& p) const {
    if (grid_offset_ == 0.0) return (p * inv_voxel_size_).array().floor().template cast<int>();
    return ((p.array() - grid_offset_) * inv_voxel_size_).floor().template cast<int>();
  }
  Eigen::Vector3d voxelCenter(const VoxelIndex& v) const {
    return ((v.cast<double>().array() + 0.5) * voxel_size_ + grid_offset_).matrix();
  }

  /// The finer level of class-adaptive resolution: voxels of half this edge, centred on
  /// this level's voxel centres and halfway between them (fine voxel 2i is centred where
  /// voxel i is), present only where the integrator refined the map. Null until enabled.
  VoxelBlockMap* fine() { return fine_.get(); }
  const VoxelBlockMap* fine() const { return fine_.get(); }
  VoxelBlockMap& enableFine() {
    if (!fine_) fine_.reset(new VoxelBlockMap(voxel_size_ * 0.5, grid_offset_ + voxel_size_ * 0.25));
    return *fine_;
  }
  /// Drops the finer level and all its blocks.
  void disableFine() { fine_.reset(); }
  static BlockIndex blockOf(const VoxelIndex& v) {
    return BlockIndex(floorDiv(v.x()), floorDiv(v.y()), floorDiv(v.z()));
  }
  static Eigen::Vector3i localOf(const VoxelIndex& v) {
    return Eigen::Vector3i(v.x() - floorDiv(v.x()) * kEdge, v.y() - floorDiv(v.y()) * kEdge,
                           v.z() - floorDiv(v.z()) * kEdge);
  }

  Block* find(const BlockIndex& b) { return blocks_.find(b); }
  const Block* find(const BlockIndex& b) const { return blocks_.find(b); }
  Block& allocate(const BlockIndex& b) { return blocks_.findOrCreate(b); }
  /// Enters a block made by the caller (block->index set; none allocated there yet).
  Block& adopt(std::unique_ptr<Block> block) { return blocks_.adopt(std::move(block)); }
  /// The voxel at global index v, or nullptr when its block is not allocated.
  const VoxelT* voxel(const VoxelIndex& v) const {
    const Block* blk = find(blockOf(v));
    if (!blk) return nullptr;
    const Eigen::Vector3i l = localOf(v);
    return &blk->at(l.x(), l.y(), l.z());
  }
  VoxelT& voxelAllocating(const VoxelIndex& v) {
    Block& blk = allocate(blockOf(v));
    const Eigen::Vector3i l = localOf(v);
    return blk.at(l.x(), l.y(), l.z());
  }

  template <typename Fn>
  void forEachBlock(Fn&& fn) const {
    blocks_.forEach([&](const Block& b) { fn(b); });
  }
  template <typename Fn>
  void forEachBlock(Fn&& fn) {
    blocks_.forEach([&](const Block& b) { fn(const_cast<Block&>(b)); });
  }
  std::vector<BlockIndex> blockIndices() const {
    std::vector<BlockIndex> out;
    out.reserve(blocks_.size());
    blocks_.forEach([&](const Block& b) { out.push_back(b.index); });
    return out;
  }
  /// Frees a block (no-op when it is not allocated).
  void erase(const BlockIndex& b) { blocks_.erase(b); }
  /// Frees every block of both levels (the finer level stays enabled, empty).
  void clear() {
    blocks_.clear();
    if (fine_) fine_->clear();
  }

 private:
  static int floorDiv(int v) { return v >= 0 ? v / kEdge : -((-v + kEdge - 1) / kEdge); }

  double voxel_size_;
  double inv_voxel_size_;
  double grid_offset_;
  FlatBlockTable<Block> blocks_;
  std::unique_ptr<VoxelBlockMap> fine_;
};

/// The map type every built-in stage shares.
using SemanticMap = VoxelBlockMap<SemanticVoxel, 8>;

}  // namespace semesh
