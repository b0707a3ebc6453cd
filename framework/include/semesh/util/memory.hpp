#pragma once
// How much memory this process may still take, from every limit Linux may put on it.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "semesh/export.hpp"

namespace semesh {

/// What this process may still allocate, and which limit says so.
struct MemoryHeadroom {
  std::int64_t bytes = 0;
  std::string limited_by;  ///< "MemAvailable", "cgroup memory.max", "RLIMIT_AS", "RLIMIT_DATA"
};

/// The least of: the system's MemAvailable (/proc/meminfo), the cgroup's memory.max less
/// its memory.current (a container or a Slurm job), and RLIMIT_AS / RLIMIT_DATA
/// (`ulimit -v`) less what the process has mapped. nullopt when no limit can be read.
SEMESH_API std::optional<MemoryHeadroom> memoryHeadroom();

/// The map's growth over its first `scans` scans carried to `expected_scans`: a warning
/// text when that would exceed the map's bytes now plus `headroom`, else nullopt.
SEMESH_API std::optional<std::string> mapGrowthWarning(std::size_t map_bytes, std::size_t scans, std::size_t expected_scans,
                                                       const MemoryHeadroom& headroom, double voxel_size);

}  // namespace semesh
