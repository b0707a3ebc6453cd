#pragma once
// Wall time of an integrator's consecutive phases, into the run report.
#include <chrono>

#include "semesh/report.hpp"

namespace semesh::tsdf {

/// Times consecutive phases into the run report (nothing without a report): each lap()
/// adds the time since the previous one (or since construction) under the phase's name.
class PhaseClock {
 public:
  explicit PhaseClock(RunReport* report) : report_(report), last_(std::chrono::steady_clock::now()) {}
  void lap(const char* phase) {
    if (!report_) return;
    const auto now = std::chrono::steady_clock::now();
    report_->addStageTime(phase, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }

 private:
  RunReport* report_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace semesh::tsdf
