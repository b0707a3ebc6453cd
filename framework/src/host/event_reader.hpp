#pragma once
// Reads the recording on its own thread, looks up each camera frame's mask there (so mask
// decoding overlaps with integration), and hands events over on a bounded queue.
#include <atomic>
#include <exception>
#include <memory>
#include <thread>

#include "semesh/util/bounded_queue.hpp"
#include "semesh/host/pipeline.hpp"

namespace semesh::detail {

struct QueuedEvent {
  SensorEvent event;
  std::shared_ptr<const PanopticMask> mask;  ///< camera frames only; null = no mask
  std::uint64_t sequence = 0;                ///< arrival order, to keep sorting stable
};

class EventReader {
 public:
  EventReader(Pipeline& pipeline, RunReport& report, std::size_t queue_depth);
  ~EventReader();
  void start();
  /// Next event, or empty at the end (or after stop()).
  std::optional<QueuedEvent> next() { return queue_.pop(); }
  /// Stops reading early (interrupt); pending pushes are dropped.
  void stop();
  /// Rethrows an exception the reader thread hit, if any.
  void rethrowIfFailed();
  /// CPU seconds the reader thread used (final once it has ended).
  double cpuSeconds() const { return cpu_s_.load(); }

 private:
  void loop();
  std::shared_ptr<const PanopticMask> maskFor(const CameraFrame& frame);

  Pipeline& pipeline_;
  RunReport& report_;
  BoundedQueue<QueuedEvent> queue_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::exception_ptr failure_;
  std::atomic<double> cpu_s_{0};
};

}  // namespace semesh::detail
