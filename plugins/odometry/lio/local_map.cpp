#include "local_map.hpp"

#include <cmath>

namespace semesh::lio {

LocalMap::LocalMap(double resolution) : res_(resolution), inv_(1.0 / resolution), slots_(1 << 16) {}

const LocalMap::Slot* LocalMap::find(Key k) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(k) & mask;; i = (i + 1) & mask) {
    const Slot& s = slots_[i];
    if (s.key == k) return &s;
    if (s.key == kEmpty) return nullptr;
  }
}

void LocalMap::grow() {
  std::vector<Slot> old(slots_.size() * 2);
  old.swap(slots_);
  count_ = 0;
  const std::size_t mask = slots_.size() - 1;
  for (const Slot& s : old) {
    if (s.key == kEmpty) continue;
    std::size_t i = hash(s.key) & mask;
    while (slots_[i].key != kEmpty) i = (i + 1) & mask;
    slots_[i] = s;
    ++count_;
  }
}

bool LocalMap::insert(const Eigen::Vector3d& p) {
  if (2 * (count_ + 1) > slots_.size()) grow();  // keep the load under one half
  const Key k = pack(static_cast<std::int64_t>(std::floor(p.x() * inv_)), static_cast<std::int64_t>(std::floor(p.y() * inv_)),
                     static_cast<std::int64_t>(std::floor(p.z() * inv_)));
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = hash(k) & mask;
  while (slots_[i].key != kEmpty) {
    if (slots_[i].key == k) return false;
    i = (i + 1) & mask;
  }
  slots_[i].key = k;
  slots_[i].point = p.cast<float>();
  ++count_;
  return true;
}

int LocalMap::nearest(const Eigen::Vector3d& q, int k, Eigen::Vector3d* out, double* sq) const {
  const std::int64_t cx = static_cast<std::int64_t>(std::floor(q.x() * inv_));
  const std::int64_t cy = static_cast<std::int64_t>(std::floor(q.y() * inv_));
  const std::int64_t cz = static_cast<std::int64_t>(std::floor(q.z() * inv_));
  int n = 0;
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const Slot* s = find(pack(cx + dx, cy + dy, cz + dz));
        if (!s) continue;
        const Eigen::Vector3d p = s->point.cast<double>();
        const double d = (p - q).squaredNorm();
        // Insertion into the sorted top-k.
        int i;
        if (n < k) {
          i = n++;
        } else {
          if (d >= sq[k - 1]) continue;
          i = k - 1;
        }
        while (i > 0 && sq[i - 1] > d) {
          sq[i] = sq[i - 1];
          out[i] = out[i - 1];
          --i;
        }
        sq[i] = d;
        out[i] = p;
      }
  return n;
}

void LocalMap::prune(const Eigen::Vector3d& c, double radius) {
  const float r2 = static_cast<float>(radius * radius);
  const Eigen::Vector3f cf = c.cast<float>();
  std::vector<Slot> keep;
  for (const Slot& s : slots_)
    if (s.key != kEmpty && (s.point - cf).squaredNorm() <= r2) keep.push_back(s);
  std::size_t size = 1 << 16;
  while (size < 2 * keep.size() + 2) size *= 2;
  slots_.assign(size, Slot{});
  count_ = 0;
  const std::size_t mask = size - 1;
  for (const Slot& s : keep) {
    std::size_t i = hash(s.key) & mask;
    while (slots_[i].key != kEmpty) i = (i + 1) & mask;
    slots_[i] = s;
    ++count_;
  }
}

}  // namespace semesh::lio
