#include "event_reader.hpp"

#include "thread_clock.hpp"

namespace semesh::detail {
namespace {

/// Whether `image` is the only header of pixels it allocated (cv::Mat counts its headers;
/// pixels wrapped from elsewhere have no count and are never owned).
bool holdsPixelsAlone(const cv::Mat& image) { return image.u != nullptr && image.u->refcount == 1 && image.u->origdata != nullptr; }

}  // namespace

EventReader::EventReader(Pipeline& pipeline, RunReport& report, std::size_t queue_depth)
    : pipeline_(pipeline), report_(report), queue_(queue_depth) {}

EventReader::~EventReader() {
  stop();
  if (thread_.joinable()) thread_.join();
}

void EventReader::start() { thread_ = std::thread([this] { loop(); }); }

void EventReader::stop() {
  stop_ = true;
  queue_.close();
}

void EventReader::rethrowIfFailed() {
  if (thread_.joinable()) thread_.join();
  if (failure_) std::rethrow_exception(failure_);
}

std::shared_ptr<const PanopticMask> EventReader::maskFor(const CameraFrame& frame) {
  if (!pipeline_.masks) return nullptr;
  std::shared_ptr<const PanopticMask> mask;
  {
    StageTimer t(report_, "masks");
    mask = pipeline_.masks->maskFor(frame);
  }
  if (!mask) {
    report_.count("masks.frames_without_mask");
    return nullptr;
  }
  bool any_prepares = !pipeline_.filters.empty();
  if (!any_prepares) return mask;
  // Filters that rewrite the mask (erosion) do so here, off the integration thread, on a
  // copy: the source may keep its mask. The pixels are copied only when something else
  // still holds them (a mask source decoding a new mask per frame hands them over).
  auto prepared = std::make_shared<PanopticMask>(*mask);
  mask.reset();
  if (!holdsPixelsAlone(prepared->segment_ids)) prepared->segment_ids = prepared->segment_ids.clone();
  StageTimer t(report_, "filters.prepare");
  for (auto& f : pipeline_.filters) f->prepareMask(*prepared);
  return prepared;
}

void EventReader::loop() {
  try {
    std::uint64_t seq = 0;
    while (!stop_) {
      QueuedEvent qe;
      bool more = false;
      {
        StageTimer t(report_, "source");
        more = pipeline_.source->next(qe.event);
      }
      if (!more) break;
      if (auto* frame = std::get_if<CameraFrame>(&qe.event)) qe.mask = maskFor(*frame);
      qe.sequence = seq++;
      if (!queue_.push(std::move(qe))) break;
    }
  } catch (...) {
    failure_ = std::current_exception();
  }
  cpu_s_.store(threadCpuSeconds());
  queue_.close();
}

}  // namespace semesh::detail
