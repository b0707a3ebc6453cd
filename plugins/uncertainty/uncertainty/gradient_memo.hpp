#pragma once
// The gradients of phi around one block while its voxels are scored, each computed once.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace semesh::unc {

/// Gradients at the voxels of a block and the ring of voxels around it, keyed by their
/// coordinates in the block's 3x3x3 neighbourhood (block voxels are 8..15 on each axis,
/// the ring 7 and 16). clear() forgets them in O(1) (entries carry a generation).
class GradientMemo {
 public:
  struct Entry {
    Eigen::Vector3d unit = Eigen::Vector3d::Zero();  ///< set when valid and norm > 0
    double norm = 0;
    bool valid = false;  ///< false: phi or a whole axis of neighbours unobserved
    std::uint32_t generation = 0;
  };

  void clear() {
    if (++generation_ == 0) {  // wrapped: really clear once every 2^32 blocks
      for (Entry& e : entries_) e.generation = 0;
      generation_ = 1;
    }
  }

  /// The entry at (x, y, z) (each in 7..16), filled by compute(entry) the first time.
  template <typename Compute>
  const Entry& at(int x, int y, int z, Compute&& compute) {
    Entry& e = entries_[static_cast<std::size_t>((x - 7) + kSide * ((y - 7) + kSide * (z - 7)))];
    if (e.generation != generation_) {
      e = Entry{};
      e.generation = generation_;
      compute(e);
    }
    return e;
  }

 private:
  static constexpr int kSide = 10;
  std::array<Entry, kSide * kSide * kSide> entries_{};
  std::uint32_t generation_ = 0;
};

}  // namespace semesh::unc
