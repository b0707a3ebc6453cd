#pragma once
// The map's memory budget checked against what the machine can give, before the first
// scan: a budget the process cannot reach ends in std::bad_alloc hours later, so it is
// refused at start with the estimate in the message.
#include <cstdint>

#include "semesh/errors.hpp"
#include "semesh/report.hpp"

namespace semesh::tsdf {

/// What a run with a map of `budget_mb` may need, from measurements of whole runs.
struct MemoryEstimate {
  // Besides the map's own blocks, each block costs the mesher's block mesh and the
  // integrator's indexes: 1.7 kB per 16 kB block at 5 mm voxels, 0.5 kB at 10 cm.
  static constexpr double kOtherBytesPerBlock = 2048;
  // Everything else: scans and images in flight, masks, the odometry's map, libraries
  // (the demo pipeline's process holds 315-350 MiB besides its map).
  static constexpr double kBaseMib = 512;

  double map_mib = 0, other_mib = 0, total_mib = 0;

  MemoryEstimate(double budget_mb, std::size_t block_bytes) {
    map_mib = budget_mb;
    other_mib = budget_mb * kOtherBytesPerBlock / static_cast<double>(block_bytes) + kBaseMib;
    total_mib = map_mib + other_mib;
  }
  /// The largest budget whose estimate fits in `headroom_mib`.
  static double largestBudgetFor(double headroom_mib, std::size_t block_bytes) {
    return (headroom_mib - kBaseMib) / (1.0 + kOtherBytesPerBlock / static_cast<double>(block_bytes));
  }
};

/// The budget of `memory_budget_mb: 0`: the largest whose estimate fits in three quarters
/// of what this process may allocate now (8192 MiB when no limit can be read; at least 64).
double automaticBudgetMib(std::size_t block_bytes);

/// Throws a ConfigError at `where` when the estimate for a budget the user gave exceeds
/// what this process may still allocate; records the estimate in the report either way.
void checkMemoryBudget(double budget_mb, bool automatic, std::size_t block_bytes, const SourceLocation& where, RunReport* report);

}  // namespace semesh::tsdf
