#pragma once
// Run progress: a redrawn bar on a terminal, or a log line every few seconds otherwise.
#include <chrono>
#include <optional>
#include <string>

namespace semesh::detail {

class ProgressLine {
 public:
  ProgressLine(bool terminal, double log_interval_s, std::optional<std::size_t> total_scans);
  ~ProgressLine();
  /// After each scan: scans done, points so far, recording time covered so far [s].
  void update(std::size_t scans, std::size_t points, double recording_s);
  /// Removes the bar (end of run).
  void done();

  // Used by the logger so that messages do not interleave with the bar.
  static void clearForLog();
  static void redrawAfterLog();

 private:
  std::string render(std::size_t scans, std::size_t points, double recording_s) const;

  bool terminal_;
  double log_interval_s_;
  std::optional<std::size_t> total_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace semesh::detail
