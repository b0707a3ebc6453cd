// A run allocates and frees the same large buffers scan after scan (clouds, masks, the
// integrator's per-scan lists) and grows its map by hundreds of MB. By default glibc gives
// blocks above 128 kB back to the kernel on free and trims the heap top past 128 kB, so
// each scan faults the same pages in again, and every 4 kB of new map is a page fault of
// its own; on a virtual machine those faults cost a tenth of a run's CPU time. So freed
// memory is kept for reuse, and the heap grows in 64 MB steps that glibc asks the kernel to
// back with 2 MB pages (transparent huge pages, glibc's `hugetlb=1`, which madvises each
// new heap region): the demo's 32-beam run then takes about 3 000 page faults instead of
// 72 000, and the map's scattered accesses miss the TLB less often (docs/benchmarks.md has
// the figures). Without the 64 MB steps the huge pages hardly apply: the main heap would
// grow by a few hundred kB at a time, less than one 2 MB page.
//
// glibc reads the huge-page setting only from GLIBC_TUNABLES when a program starts, so the
// program is started once more with it set (an exec of the same binary, about 10 ms); the
// restarted process then takes the variable out of its environment, so the programs it
// starts (child runs, Slurm, Python) see the user's environment.
#include "semesh/util/malloc_tuning.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

namespace semesh {

namespace {

constexpr const char* kTunables =
    "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864:glibc.malloc.mmap_threshold=33554432:"
    "glibc.malloc.trim_threshold=536870912";
constexpr const char* kRestartedMarker = "SEMESH_RESTARTED_WITH_TUNABLES";

std::string settings = "glibc defaults";

bool hugePagesAvailable() {
  std::ifstream file("/sys/kernel/mm/transparent_hugepage/enabled");  // "always [madvise] never"
  std::string modes;
  return std::getline(file, modes) && modes.find("[never]") == std::string::npos;
}

}  // namespace

void tuneMallocForRuns(char** argv) {
  if (std::getenv(kRestartedMarker)) {  // the restarted process: the settings are in effect
    unsetenv(kRestartedMarker);
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::string(tunables) == kTunables) {
      unsetenv("GLIBC_TUNABLES");
      settings = "huge pages";
      return;
    }
  }
  for (const char* own : {"MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "GLIBC_TUNABLES"}) {
    if (std::getenv(own)) {
      settings = "your settings";
      return;
    }
  }
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer brings its own allocator: glibc's settings would not reach it.
  settings = "the sanitizer's allocator";
  return;
#endif
  if (hugePagesAvailable() && argv && argv[0]) {
    setenv("GLIBC_TUNABLES", kTunables, 1);
    setenv(kRestartedMarker, "1", 1);
    execv("/proc/self/exe", argv);  // returns only when it failed (no /proc)
    unsetenv("GLIBC_TUNABLES");
    unsetenv(kRestartedMarker);
  }
  // What mallopt can set: freed memory kept (huge pages are not among its settings).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest: blocks below it come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  settings = "freed memory kept";
}

std::string mallocSettings() { return settings; }

}  // namespace semesh
