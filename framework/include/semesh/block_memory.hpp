#pragma once
// Memory for voxel blocks, handed out from 2 MiB chunks that the kernel is asked to back
// with transparent huge pages.
//
// Why: a scan's bands land in a few thousand 16 KiB blocks spread over tens of MiB. With
// 4 KiB pages every block spans four pages, and the integrator's band walk spent much of
// its time on address translation (on a VM a TLB miss walks two page tables). One 2 MiB
// page covers 127 blocks. Debian's kernels default to THP on madvise, so the chunks ask
// for it; where the kernel says no, they are ordinary pages and nothing else changes.
#include <cstddef>

namespace semesh {

/// Memory for one block of `bytes` (the same size for every block of one type). Thread
/// safe. Sizes above a quarter of a chunk come from the ordinary heap.
void* allocateBlockMemory(std::size_t bytes);
/// Gives back memory from allocateBlockMemory(bytes); it is kept for the next block of
/// that size rather than returned to the system.
void releaseBlockMemory(void* memory, std::size_t bytes) noexcept;

/// Bytes held in chunks (in use or kept for reuse), over all block sizes.
std::size_t blockMemoryReserved();
/// Bytes of the chunks' slots handed out and not released (slot = size rounded up to 64).
std::size_t blockMemoryInUse();

}  // namespace semesh
