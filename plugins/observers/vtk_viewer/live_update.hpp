#pragma once
// What the pipeline thread hands to the viewer's render thread after a scan: the block
// meshes that changed, the new pose, the scan and the camera frame. Updates the render
// thread has not taken yet are merged (newest wins per block), so a slow renderer never
// holds the pipeline up and never misses a block.
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "semesh/mesh.hpp"
#include "semesh/messages.hpp"
#include "semesh/voxel_block_map.hpp"
#include "semesh/viewer/view_data.hpp"

namespace semesh::live {

struct BlockOrder {
  bool operator()(const BlockIndex& a, const BlockIndex& b) const {
    return a.x() != b.x() ? a.x() < b.x() : (a.y() != b.y() ? a.y() < b.y() : a.z() < b.z());
  }
};

struct LiveUpdate {
  /// Block -> its triangles now; null: the block has none any more.
  std::map<BlockIndex, std::shared_ptr<const SemanticMesh>, BlockOrder> blocks;
  std::vector<Eigen::Vector3f> new_positions;   ///< trajectory points since the last update
  std::shared_ptr<const view::ViewData> scan;   ///< the newest scan in the world frame, with labels
  std::optional<LabelledFrame> frame;           ///< the newest camera frame (shares its pixels)
  std::size_t scan_number = 0;

  bool empty() const { return blocks.empty() && new_positions.empty() && !scan && !frame; }

  /// Folds a newer update into this one.
  void merge(LiveUpdate&& newer) {
    for (auto& [b, m] : newer.blocks) blocks[b] = std::move(m);
    new_positions.insert(new_positions.end(), newer.new_positions.begin(), newer.new_positions.end());
    if (newer.scan) scan = std::move(newer.scan);
    if (newer.frame) frame = std::move(newer.frame);
    if (newer.scan_number) scan_number = newer.scan_number;
  }
};

/// One slot between the two threads.
class UpdateMailbox {
 public:
  void post(LiveUpdate&& u) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.merge(std::move(u));
  }
  /// True while block meshes posted earlier wait for the render thread.
  bool holdsBlocks() {
    std::lock_guard<std::mutex> lock(mutex_);
    return !pending_.blocks.empty();
  }
  /// Moves everything posted since the last take() into `out`; false when nothing was.
  bool take(LiveUpdate& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_.empty()) return false;
    out = std::move(pending_);
    pending_ = LiveUpdate{};
    return true;
  }

 private:
  std::mutex mutex_;
  LiveUpdate pending_;
};

}  // namespace semesh::live
