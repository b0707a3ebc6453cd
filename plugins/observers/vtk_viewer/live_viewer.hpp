#pragma once
// The live window: its own thread owns every VTK object (VTK's OpenGL windows are not
// thread-safe), renders at a capped rate and only when something changed, and takes the
// pipeline's updates from a mailbox.
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "semesh/viewer/colouring.hpp"
#include "live_update.hpp"

namespace semesh::live {

struct ViewerSettings {
  int width = 1280, height = 800;
  double max_fps = 5.0;
  double render_share = 0.1;  ///< drawing may take at most this share of wall time
  std::string colour = "label";  ///< the mesh colouring at start
  double point_size = 2.0;
  bool show_scan = true, show_trajectory = true, show_camera = true;
  std::string screenshot_dir = ".";  ///< where the 'k' key writes
  const ClassTable* classes = nullptr;
  double tau_sem = 0.5, tau_geom = 0.5;
  int chunk_blocks = 4;  ///< blocks per chunk edge: one VTK actor per chunk
};

class LiveViewer {
 public:
  /// Opens the window (throws DataError when it cannot) and starts rendering.
  explicit LiveViewer(const ViewerSettings& settings);
  ~LiveViewer();  ///< closes the window and joins the render thread
  LiveViewer(const LiveViewer&) = delete;
  LiveViewer& operator=(const LiveViewer&) = delete;

  void post(LiveUpdate&& update) { mailbox_.post(std::move(update)); }
  /// False while the render thread has not yet taken the block meshes posted before.
  bool readyForBlocks() { return !mailbox_.holdsBlocks(); }
  bool closed() const { return closed_; }

  /// Blocks while the user has paused the run (space), letting one scan through per
  /// step ('n'); returns at once when not paused, when the window closes or on `stop`.
  void waitWhilePaused(const std::atomic<bool>* stop);
  /// Renders everything posted so far and writes a PNG (waits for it); throws DataError
  /// when it could not be written.
  void screenshot(const std::string& png);
  /// Waits until the user closes the window (or `stop`).
  void waitUntilClosed(const std::atomic<bool>* stop);
  /// Handles `key` as if it were typed into the window (for tests and scripts).
  void pressKey(char key);
  bool paused() {
    std::lock_guard<std::mutex> lock(mutex_);
    return paused_;
  }
  /// The mesh colouring in use (keys 1-6 change it).
  std::string colourMode() {
    std::lock_guard<std::mutex> lock(mutex_);
    return mode_;
  }
  /// Frames rendered so far (for the report).
  std::size_t framesRendered() const { return frames_; }

 private:
  struct Scene;
  void run();

  ViewerSettings settings_;
  UpdateMailbox mailbox_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool started_ = false, paused_ = false;
  int steps_ = 0;
  std::string start_error_;
  std::string screenshot_request_, screenshot_error_, mode_;
  std::vector<char> typed_;  ///< pressKey() keys waiting for the render thread
  bool screenshot_done_ = false;
  std::atomic<bool> closed_{false}, close_request_{false};
  std::atomic<std::size_t> frames_{0};

  friend struct Scene;
};

}  // namespace semesh::live
