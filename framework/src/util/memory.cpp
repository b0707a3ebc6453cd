#include "semesh/util/memory.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <fstream>
#include <iomanip>
#include <sstream>

namespace semesh {

namespace {

std::optional<std::int64_t> memAvailable() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::int64_t kib = 0;
  std::string unit;
  while (in >> key >> kib) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kib * 1024;
  }
  return std::nullopt;
}

std::optional<std::int64_t> readNumber(const std::string& file) {
  std::ifstream in(file);
  std::string text;
  if (!(in >> text) || text == "max") return std::nullopt;
  try {
    return static_cast<std::int64_t>(std::stoll(text));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// memory.max less memory.current of this process's cgroup (v2), or the v1 equivalents.
std::optional<std::int64_t> cgroupHeadroom() {
  std::ifstream in("/proc/self/cgroup");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("0::", 0) != 0) continue;
    const std::string dir = "/sys/fs/cgroup" + line.substr(3);
    const auto max = readNumber(dir + "/memory.max"), used = readNumber(dir + "/memory.current");
    if (max && used) return *max - *used;
  }
  const auto max = readNumber("/sys/fs/cgroup/memory/memory.limit_in_bytes"),
             used = readNumber("/sys/fs/cgroup/memory/memory.usage_in_bytes");
  // v1 reports "no limit" as a huge number rather than "max".
  if (max && used && *max < (std::int64_t{1} << 60)) return *max - *used;
  return std::nullopt;
}

/// The soft limit less what is mapped (`field` of /proc/self/statm: 0 all, 5 data + stack).
std::optional<std::int64_t> rlimitHeadroom(int resource, int statm_field) {
  rlimit lim{};
  if (getrlimit(resource, &lim) != 0 || lim.rlim_cur == RLIM_INFINITY) return std::nullopt;
  std::ifstream statm("/proc/self/statm");
  std::int64_t pages = 0;
  for (int i = 0; i <= statm_field; ++i)
    if (!(statm >> pages)) return std::nullopt;
  return static_cast<std::int64_t>(lim.rlim_cur) - pages * static_cast<std::int64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace

std::optional<MemoryHeadroom> memoryHeadroom() {
  std::optional<MemoryHeadroom> least;
  auto consider = [&](const std::optional<std::int64_t>& bytes, const char* what) {
    if (bytes && (!least || *bytes < least->bytes)) least = MemoryHeadroom{*bytes, what};
  };
  consider(memAvailable(), "MemAvailable");
  consider(cgroupHeadroom(), "cgroup memory.max");
  consider(rlimitHeadroom(RLIMIT_AS, 0), "RLIMIT_AS");
  consider(rlimitHeadroom(RLIMIT_DATA, 5), "RLIMIT_DATA");
  return least;
}

std::optional<std::string> mapGrowthWarning(std::size_t map_bytes, std::size_t scans, std::size_t expected_scans,
                                            const MemoryHeadroom& headroom, double voxel_size) {
  if (scans == 0 || expected_scans <= scans) return std::nullopt;
  const double projected = static_cast<double>(map_bytes) / static_cast<double>(scans) * static_cast<double>(expected_scans);
  const double can_have = static_cast<double>(map_bytes) + static_cast<double>(headroom.bytes);
  if (projected <= can_have) return std::nullopt;
  constexpr double kGib = 1024.0 * 1024.0 * 1024.0;
  std::ostringstream msg;
  msg << std::fixed << std::setprecision(1) << "at the rate of its first " << scans << " scans the map would grow to about "
      << projected / kGib << " GiB by the recording's end (" << expected_scans << " scans), more than the " << can_have / kGib
      << " GiB this process can have (" << headroom.limited_by << "): the run will stop at integrator.memory_budget_mb; a larger "
      << "map.voxel_size (now " << std::setprecision(3) << voxel_size << " m) grows far less";
  return msg.str();
}

}  // namespace semesh
