#pragma once
// Writes the labelled scans (OUT/labelled/<stamp>.pcd) on a thread of their own: 200 scans
// of 32 x 1024 points are 217 MB, and writing them on the pipeline's main thread put the
// copies and system calls on its critical path. Each file is still written whole or not
// at all (temporary file, then rename); a failed write is rethrown by the next write() or
// by finish(), naming the file. The file's bytes are PCL's binary PCD, packed in memory by
// the caller and written in one call (semesh/util/pcd_binary.hpp says why not PCL's own
// writer).
#include <exception>
#include <mutex>
#include <string>
#include <thread>

#include "semesh/errors.hpp"
#include "semesh/util/bounded_queue.hpp"
#include "semesh/util/pcd_binary.hpp"
#include "semesh/point_types.hpp"
#include "semesh/util/atomic_file.hpp"

namespace semesh::transfer {

class LabelledScanWriter {
 public:
  LabelledScanWriter() : queue_(kQueued), thread_([this] { loop(); }) {}
  ~LabelledScanWriter() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }
  LabelledScanWriter(const LabelledScanWriter&) = delete;
  LabelledScanWriter& operator=(const LabelledScanWriter&) = delete;

  /// Queues the file of `cloud` for `path` (waits while kQueued scans are still unwritten).
  /// The bytes are packed here: that costs about what copying the cloud for the thread
  /// would, and the copy is saved.
  void write(const std::string& path, const LabelledCloud& cloud) {
    rethrowIfFailed();
    Job job{path, {}};
    packPcdBinary(cloud, job.bytes);
    queue_.push(std::move(job));
  }

  /// Writes what is queued, then rethrows the first failure, if any.
  void finish() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    rethrowIfFailed();
  }

 private:
  static constexpr std::size_t kQueued = 4;
  struct Job {
    std::string path;
    std::string bytes;  ///< the whole file
  };

  void loop() {
    while (auto job = queue_.pop()) {
      if (failed()) continue;  // the run stops at the next write(); drain without writing
      std::exception_ptr failure;
      try {
        AtomicFile file(job->path);
        file.stream().write(job->bytes.data(), static_cast<std::streamsize>(job->bytes.size()));
        file.commit();  // checks the write: a full disk is a DataError naming the file
      } catch (const Error&) {
        failure = std::current_exception();
      } catch (const std::exception& e) {
        failure = std::make_exception_ptr(DataError(job->path, std::string("cannot be written: ") + e.what()));
      }
      if (failure) {
        std::lock_guard<std::mutex> lock(mutex_);
        failure_ = failure;
      }
    }
  }
  bool failed() {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<bool>(failure_);
  }
  void rethrowIfFailed() {
    std::exception_ptr f;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      f = failure_;
    }
    if (f) std::rethrow_exception(f);
  }

  BoundedQueue<Job> queue_;
  std::mutex mutex_;
  std::exception_ptr failure_;
  std::thread thread_;  // last: it starts once the members it uses exist
};

}  // namespace semesh::transfer
