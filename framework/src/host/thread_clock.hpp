#pragma once
// CPU time of the calling thread and of the whole process, for report.json's per-thread
// accounting (busy and idle time of the reader, main and map threads).
#include <sys/resource.h>
#include <time.h>

namespace semesh::detail {

inline double threadCpuSeconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// User plus system time of every thread of the process so far.
inline double processCpuSeconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

}  // namespace semesh::detail
