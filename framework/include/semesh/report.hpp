#pragma once
// What a run did: counters (skipped points, frames without masks, ...), per-stage times,
// warnings, free-form sections from stages. Written as DIR/report.json at the end.
#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "semesh/export.hpp"

namespace semesh {

class SEMESH_API RunReport {
 public:
  /// Adds n to a named counter, e.g. count("source.points_dropped_nan", 12).
  void count(const std::string& name, std::int64_t n = 1);
  std::int64_t counter(const std::string& name) const;
  /// Adds elapsed seconds to a stage's time; `per_scan` also keeps it as one sample of the
  /// stage's per-scan time distribution (median, p95 in the report).
  void addStageTime(const std::string& stage, double seconds, bool per_scan = false);
  /// Median, 95th percentile and maximum of a stage's per-scan samples, in milliseconds.
  std::map<std::string, std::array<double, 3>> perScanMillis() const;
  double stageTime(const std::string& stage) const;
  /// A warning that is logged once and listed in the report (repeats are counted).
  void warnOnce(const std::string& key, const std::string& message);
  /// A stage's own section (e.g. the uncertainty table) under "sections".
  void setSection(const std::string& name, const nlohmann::json& value);
  void set(const std::string& key, const nlohmann::json& value);

  nlohmann::json toJson() const;
  std::map<std::string, std::int64_t> counters() const;
  std::map<std::string, double> stageTimes() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::int64_t> counters_;
  std::map<std::string, double> stage_seconds_;
  std::map<std::string, std::vector<float>> stage_samples_;
  std::map<std::string, std::pair<std::string, std::int64_t>> warnings_;
  nlohmann::json sections_ = nlohmann::json::object();
  nlohmann::json values_ = nlohmann::json::object();
};

/// Adds the time of its scope to report.addStageTime(stage).
class StageTimer {
 public:
  StageTimer(RunReport& report, std::string stage, bool per_scan = false)
      : report_(report), stage_(std::move(stage)), per_scan_(per_scan), start_(std::chrono::steady_clock::now()) {}
  ~StageTimer() {
    report_.addStageTime(stage_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(), per_scan_);
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  RunReport& report_;
  std::string stage_;
  bool per_scan_;
  std::chrono::steady_clock::time_point start_;
};

/// Peak resident set size of this process so far, bytes.
SEMESH_API std::int64_t peakRssBytes();
/// Current resident set size, bytes (0 where it cannot be read).
SEMESH_API std::int64_t currentRssBytes();
/// Page faults this process has taken so far that needed no disk (first touches of memory).
SEMESH_API std::int64_t minorPageFaults();

}  // namespace semesh
