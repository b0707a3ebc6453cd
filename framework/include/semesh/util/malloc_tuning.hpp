#pragma once
// glibc's malloc, set for a run (the `semesh` command's first act; the .cpp says why and
// what). A library user (the Python module, a test) keeps glibc's defaults.
#include <string>

#include "semesh/export.hpp"

namespace semesh {

/// Sets the process's malloc up for a run. Where the kernel has transparent huge pages this
/// starts the program again (execv of /proc/self/exe with `argv`) with the settings in
/// GLIBC_TUNABLES, the only place glibc reads them from; the restarted process removes them
/// from its environment again. Call it first in main(), before any thread starts.
SEMESH_API void tuneMallocForRuns(char** argv);

/// What tuneMallocForRuns() made of this process, for report.json: "huge pages" (the heap
/// in 64 MB steps backed by 2 MB pages, freed memory kept), "freed memory kept" (no huge
/// pages here), "your settings" (MALLOC_* or GLIBC_TUNABLES were set), "the sanitizer's
/// allocator" (an AddressSanitizer build) or "glibc defaults" (not called).
SEMESH_API std::string mallocSettings();

}  // namespace semesh
