#pragma once
// One spatial key and one hash table for everything that files 3D integer cells: map
// blocks, the uncertainty stage's block statistics, lio's local map, the evaluation's
// grids, the viewer's chunks.
//
// Why a table of our own and not std::unordered_map (or robin-map): the keys are 64-bit
// integers stored inline beside their values, so a lookup is one probe into a flat array
// instead of a pointer chase per node; deletion is backward-shift, so no tombstones build
// up in a map whose blocks come and go; and iteration runs over the slot array, so its
// order depends only on the keys and the order they were inserted in, never on
// allocation addresses. The map's blocks are exported in that order, so the same run
// writes the same mesh, byte for byte.
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace semesh {

/// 21 bits per axis: cells in [-2^20, 2^20) on each axis (over 400 km at 5 cm voxels).
/// Coordinates outside wrap around (modulo 2^21), so keep grids within that range.
constexpr int kSpatialKeyBitsPerAxis = 21;

/// The key of integer cell (x, y, z): each coordinate offset by 2^20 into 21 bits, x
/// lowest. Never equal to FlatKeyTable's empty marker (the top bit is always 0).
inline std::uint64_t spatialKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kOffset = std::int64_t{1} << (kSpatialKeyBitsPerAxis - 1);
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kSpatialKeyBitsPerAxis) - 1;
  auto part = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kOffset) & kMask; };
  return part(x) | part(y) << kSpatialKeyBitsPerAxis | part(z) << (2 * kSpatialKeyBitsPerAxis);
}

inline std::uint64_t spatialKey(const Eigen::Vector3i& cell) { return spatialKey(cell.x(), cell.y(), cell.z()); }

/// The key of the cell of edge 1 / inv_cell that holds p (cell i spans [i, i + 1) / inv_cell).
template <typename Scalar>
std::uint64_t spatialKeyOf(const Eigen::Matrix<Scalar, 3, 1>& p, double inv_cell) {
  auto cell = [inv_cell](Scalar v) { return static_cast<std::int64_t>(std::floor(static_cast<double>(v) * inv_cell)); };
  return spatialKey(cell(p.x()), cell(p.y()), cell(p.z()));
}

/// MurmurHash3's 64-bit finaliser: every key bit reaches the low bits a power-of-two table
/// keeps (one multiply is not enough for packed x/y/z keys: y and z would hardly move them).
inline std::uint64_t mixBits(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ULL;
  k ^= k >> 33;
  return k;
}

/// Open-addressing hash table from a 64-bit key (a spatialKey, or any key but kNoKey) to
/// a value stored inline: linear probing over a power-of-two slot array, which doubles
/// before its load passes `max_load_percent`, and backward-shift deletion. Pointers and
/// references into it are valid until the next insertion or erasure.
template <typename Value>
class FlatKeyTable {
 public:
  static constexpr std::uint64_t kNoKey = ~std::uint64_t{0};

  /// The slot array gets `first_capacity` slots (a power of two) at the first insertion.
  explicit FlatKeyTable(std::size_t first_capacity = 1024, unsigned max_load_percent = 75)
      : first_capacity_(first_capacity), max_load_percent_(max_load_percent) {}

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return slots_.size(); }
  /// Memory of the slot array (not of what the values point to).
  std::size_t bytes() const { return slots_.capacity() * sizeof(Slot); }

  Value* find(std::uint64_t key) { return const_cast<Value*>(std::as_const(*this).find(key)); }
  const Value* find(std::uint64_t key) const {
    if (slots_.empty()) return nullptr;
    for (std::size_t i = home(key);; i = (i + 1) & mask_) {
      const Slot& s = slots_[i];
      if (s.key == kNoKey) return nullptr;
      if (s.key == key) return &s.value;
    }
  }

  /// Asks the CPU to fetch `key`'s home slot: a search over many cells issues these first
  /// and then looks the cells up, so that their cache misses overlap.
  void prefetch(std::uint64_t key) const {
    if (!slots_.empty()) __builtin_prefetch(&slots_[home(key)]);
  }

  /// The value under `key`; when there is none, `make()` is stored there first and
  /// `*inserted` (if given) says so.
  template <typename Make>
  Value& findOrInsert(std::uint64_t key, Make&& make, bool* inserted = nullptr) {
    if (Value* v = find(key)) {
      if (inserted) *inserted = false;
      return *v;
    }
    if (inserted) *inserted = true;
    return insertNew(key, make());
  }

  /// Stores `value` under `key`, which the table must not hold yet.
  Value& insertNew(std::uint64_t key, Value value) {
    if ((size_ + 1) * 100 > slots_.size() * max_load_percent_) grow();
    return place(key, std::move(value));
  }

  /// Removes `key`'s entry; false when there was none.
  bool erase(std::uint64_t key) {
    if (slots_.empty()) return false;
    std::size_t i = home(key);
    for (;; i = (i + 1) & mask_) {
      if (slots_[i].key == kNoKey) return false;
      if (slots_[i].key == key) break;
    }
    slots_[i] = Slot{};
    --size_;
    // Backward shift: pull later members of the probe run into the hole, so that lookups
    // never need a tombstone to keep probing past it.
    for (std::size_t j = (i + 1) & mask_; slots_[j].key != kNoKey; j = (j + 1) & mask_) {
      const std::size_t h = home(slots_[j].key);
      const bool movable = i <= j ? (h <= i || h > j) : (h <= i && h > j);
      if (movable) {
        slots_[i] = std::move(slots_[j]);
        slots_[j] = Slot{};
        i = j;
      }
    }
    return true;
  }

  void clear() {
    slots_.clear();
    mask_ = 0;
    size_ = 0;
  }

  /// fn(key, value) for every entry, in slot order.
  template <typename Fn>
  void forEach(Fn&& fn) const {
    for (const Slot& s : slots_)
      if (s.key != kNoKey) fn(s.key, s.value);
  }
  template <typename Fn>
  void forEach(Fn&& fn) {
    for (Slot& s : slots_)
      if (s.key != kNoKey) fn(s.key, s.value);
  }

 private:
  struct Slot {
    std::uint64_t key = kNoKey;
    Value value{};
  };
  std::size_t home(std::uint64_t key) const { return static_cast<std::size_t>(mixBits(key)) & mask_; }
  Value& place(std::uint64_t key, Value value) {
    std::size_t i = home(key);
    while (slots_[i].key != kNoKey) i = (i + 1) & mask_;
    slots_[i].key = key;
    slots_[i].value = std::move(value);
    ++size_;
    return slots_[i].value;
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_ = std::vector<Slot>(old.empty() ? first_capacity_ : old.size() * 2);
    mask_ = slots_.size() - 1;
    size_ = 0;
    for (Slot& s : old)
      if (s.key != kNoKey) place(s.key, std::move(s.value));
  }

  std::vector<Slot> slots_;
  std::size_t mask_ = 0, size_ = 0;
  std::size_t first_capacity_;
  unsigned max_load_percent_;
};

}  // namespace semesh
