#include "memory_budget.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "semesh/util/memory.hpp"

namespace semesh::tsdf {

constexpr double kMib = 1024.0 * 1024.0;

double automaticBudgetMib(std::size_t block_bytes) {
  const auto headroom = memoryHeadroom();
  if (!headroom) return 8192;
  // Three quarters: other processes take memory during the run, and the estimate is one.
  const double usable_mib = 0.75 * static_cast<double>(headroom->bytes) / kMib;
  return std::max(64.0, std::floor(MemoryEstimate::largestBudgetFor(usable_mib, block_bytes)));
}

void checkMemoryBudget(double budget_mb, bool automatic, std::size_t block_bytes, const SourceLocation& where, RunReport* report) {
  const MemoryEstimate e(budget_mb, block_bytes);
  const auto headroom = memoryHeadroom();
  if (report) {
    nlohmann::json j{{"map_budget_mib", e.map_mib}, {"automatic", automatic}, {"other_mib", e.other_mib}, {"total_mib", e.total_mib}};
    if (headroom) j["available_mib"] = static_cast<double>(headroom->bytes) / kMib, j["limited_by"] = headroom->limited_by;
    report->set("memory_estimate", j);
  }
  // An automatic budget was made to fit when the stage was built; it is not refused for
  // what other processes took since.
  if (automatic || !headroom || e.total_mib * kMib <= static_cast<double>(headroom->bytes)) return;
  const double available_mib = static_cast<double>(headroom->bytes) / kMib;
  const double fits = std::floor(MemoryEstimate::largestBudgetFor(available_mib, block_bytes));
  std::ostringstream msg;
  msg << std::fixed << std::setprecision(0) << "'integrator.memory_budget_mb': the map may grow to " << e.map_mib
      << " MiB; with its mesh and indexes and the rest of the run (" << e.other_mib << " MiB) that is about " << e.total_mib
      << " MiB, but this process can have only " << available_mib << " MiB (" << headroom->limited_by << "): ";
  if (fits >= 1)
    msg << "set integrator.memory_budget_mb to at most " << fits << " (the run then stops at that size and exports what it has)";
  else
    msg << "there is not enough memory for any map";
  throw ConfigError(where, msg.str());
}

}  // namespace semesh::tsdf
