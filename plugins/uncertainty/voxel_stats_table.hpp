#pragma once
// Point statistics for the voxels points fell in, in one open-addressing table keyed by
// voxel: only surface voxels ever get points, so this is a few MB where a per-block array
// would be tens (and the accumulation was bound by cache misses into it).
#include <cstdint>
#include <vector>

#include "evidence.hpp"

namespace semesh::unc {

class VoxelStatsTable {
 public:
  static std::uint64_t key(const Eigen::Vector3i& v) {
    auto part = [](int c) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(c + (1 << 20)) & 0x1FFFFFu); };
    return part(v.x()) | part(v.y()) << 21 | part(v.z()) << 42;
  }
  /// The statistics of voxel v, created empty when absent.
  PointStats& at(const Eigen::Vector3i& v) {
    if ((size_ + 1) * 2 > slots_.size()) grow();
    const std::uint64_t k = key(v);
    std::size_t i = hash(k) & mask_;
    while (slots_[i].used && slots_[i].key != k) i = (i + 1) & mask_;
    if (!slots_[i].used) {
      slots_[i].used = true;
      slots_[i].key = k;
      ++size_;
    }
    return slots_[i].stats;
  }
  /// The statistics of voxel v, or nullptr.
  const PointStats* find(const Eigen::Vector3i& v) const {
    if (slots_.empty()) return nullptr;
    const std::uint64_t k = key(v);
    for (std::size_t i = hash(k) & mask_; slots_[i].used; i = (i + 1) & mask_)
      if (slots_[i].key == k) return &slots_[i].stats;
    return nullptr;
  }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return slots_.size() * sizeof(Slot); }

 private:
  struct Slot {
    std::uint64_t key = 0;
    PointStats stats;
    bool used = false;
  };
  static std::size_t hash(std::uint64_t k) { return static_cast<std::size_t>(mixBits(k)); }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_ = std::vector<Slot>(old.empty() ? 1 << 14 : old.size() * 2);
    mask_ = slots_.size() - 1;
    size_ = 0;
    for (const Slot& s : old)
      if (s.used) {
        std::size_t i = hash(s.key) & mask_;
        while (slots_[i].used) i = (i + 1) & mask_;
        slots_[i] = s;
        ++size_;
      }
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, size_ = 0;
};

}  // namespace semesh::unc
