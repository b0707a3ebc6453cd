#include "semesh/report.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "semesh/log.hpp"

namespace semesh {

void RunReport::count(const std::string& name, std::int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_[name] += n;
}

std::int64_t RunReport::counter(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second;
}

void RunReport::addStageTime(const std::string& stage, double seconds, bool per_scan) {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_seconds_[stage] += seconds;
  if (per_scan) stage_samples_[stage].push_back(static_cast<float>(seconds));
}

std::map<std::string, std::array<double, 3>> RunReport::perScanMillis() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, std::array<double, 3>> out;
  for (const auto& kv : stage_samples_) {
    std::vector<float> v = kv.second;
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) { return 1e3 * v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))]; };
    out[kv.first] = {at(0.5), at(0.95), 1e3 * v.back()};
  }
  return out;
}

double RunReport::stageTime(const std::string& stage) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = stage_seconds_.find(stage);
  return it == stage_seconds_.end() ? 0.0 : it->second;
}

void RunReport::warnOnce(const std::string& key, const std::string& message) {
  bool first = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& w = warnings_[key];
    first = w.second == 0;
    w.first = message;
    ++w.second;
  }
  if (first) logWarn(message);
}

void RunReport::setSection(const std::string& name, const nlohmann::json& value) {
  std::lock_guard<std::mutex> lock(mutex_);
  sections_[name] = value;
}

void RunReport::set(const std::string& key, const nlohmann::json& value) {
  std::lock_guard<std::mutex> lock(mutex_);
  values_[key] = value;
}

nlohmann::json RunReport::toJson() const {
  nlohmann::json per_scan = nlohmann::json::object();
  for (const auto& kv : perScanMillis()) per_scan[kv.first] = {{"median_ms", kv.second[0]}, {"p95_ms", kv.second[1]}, {"max_ms", kv.second[2]}};
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json j = values_;
  j["stage_ms_per_scan"] = per_scan;
  j["counters"] = counters_;
  j["stage_seconds"] = stage_seconds_;
  nlohmann::json warnings = nlohmann::json::array();
  for (const auto& w : warnings_) warnings.push_back({{"key", w.first}, {"message", w.second.first}, {"count", w.second.second}});
  j["warnings"] = warnings;
  j["sections"] = sections_;
  return j;
}

std::map<std::string, std::int64_t> RunReport::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

std::map<std::string, double> RunReport::stageTimes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stage_seconds_;
}

std::int64_t peakRssBytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return static_cast<std::int64_t>(usage.ru_maxrss) * 1024;  // Linux reports KiB
}

std::int64_t minorPageFaults() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return static_cast<std::int64_t>(usage.ru_minflt);
}

std::int64_t currentRssBytes() {
  std::ifstream statm("/proc/self/statm");
  long long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0;
  return pages_resident * static_cast<std::int64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace semesh
