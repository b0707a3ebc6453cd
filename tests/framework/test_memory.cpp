// memoryHeadroom: what this process may still allocate, read from every limit Linux puts
// on it. The rlimit case runs in a child, so that the limit does not outlive the test.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include <gtest/gtest.h>

#include "semesh/util/memory.hpp"

using namespace semesh;

namespace {

std::int64_t mappedBytes() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::int64_t>(sysconf(_SC_PAGESIZE));
}

std::int64_t memAvailableFromProc() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  std::int64_t kib = 0;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return -1;
}

}  // namespace

TEST(MemoryHeadroom, IsAtMostWhatTheSystemHasAvailable) {
  const auto h = memoryHeadroom();
  ASSERT_TRUE(h.has_value());
  const std::int64_t available = memAvailableFromProc();
  ASSERT_GT(available, 0);
  // MemAvailable moves while other processes run: compare with some slack.
  EXPECT_LE(h->bytes, available + (std::int64_t{256} << 20)) << h->limited_by;
  EXPECT_GT(h->bytes, 0) << h->limited_by;
}

TEST(MemoryHeadroom, AnAddressSpaceLimitIsTheLimitThatCounts) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // 1 GiB above what is mapped now: the headroom must say about 1 GiB, and why.
    const std::int64_t extra = std::int64_t{1} << 30;
    rlimit lim{};
    lim.rlim_cur = static_cast<rlim_t>(mappedBytes() + extra);
    lim.rlim_max = RLIM_INFINITY;
    if (setrlimit(RLIMIT_AS, &lim) != 0) _exit(10);
    const auto h = memoryHeadroom();
    if (!h) _exit(11);
    if (h->limited_by != "RLIMIT_AS") _exit(12);
    if (h->bytes > extra || h->bytes < extra - (std::int64_t{64} << 20)) _exit(13);
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: setrlimit failed, 11: no headroom, 12: another limit named, 13: a wrong amount";
}

TEST(MapGrowth, AMapThatWouldOutgrowTheMemoryIsWarnedOfEarly) {
  const MemoryHeadroom headroom{std::int64_t{2} << 30, "MemAvailable"};  // 2 GiB more to have
  // 10 scans made 1 GiB: 200 scans would make 20 GiB, far more than 1 + 2 GiB.
  const auto warning = mapGrowthWarning(std::size_t{1} << 30, 10, 200, headroom, 0.005);
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("at the rate of its first 10 scans the map would grow to about 20.0 GiB by the recording's end (200 scans), "
                          "more than the 3.0 GiB this process can have (MemAvailable)"),
            std::string::npos)
      << *warning;
  EXPECT_NE(warning->find("map.voxel_size (now 0.005 m)"), std::string::npos) << *warning;
  // 30 scans would make 3 GiB: that fits.
  EXPECT_FALSE(mapGrowthWarning(std::size_t{1} << 30, 10, 30, headroom, 0.1).has_value());
  // The recording ends within the scans seen: nothing to project.
  EXPECT_FALSE(mapGrowthWarning(std::size_t{1} << 30, 10, 10, headroom, 0.1).has_value());
  EXPECT_FALSE(mapGrowthWarning(0, 0, 200, headroom, 0.1).has_value());
}
