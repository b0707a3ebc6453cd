#include "semesh/block_memory.hpp"

#include <sys/mman.h>

#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

// Under AddressSanitizer, slots not handed out are poisoned, so that a use after release
// is still reported although the memory stays in the pool.
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/asan_interface.h>
#define SEMESH_POISON(p, n) ASAN_POISON_MEMORY_REGION(p, n)
#define SEMESH_UNPOISON(p, n) ASAN_UNPOISON_MEMORY_REGION(p, n)
#else
#define SEMESH_POISON(p, n) ((void)(p), (void)(n))
#define SEMESH_UNPOISON(p, n) ((void)(p), (void)(n))
#endif

namespace semesh {
namespace {

constexpr std::size_t kChunkBytes = std::size_t{2} << 20;  // one x86-64 huge page
constexpr std::size_t kAlign = 64;                          // a cache line

std::size_t slotBytes(std::size_t bytes) { return (bytes + kAlign - 1) / kAlign * kAlign; }

/// One pool per block size: a free list, and the unused tail of the newest chunk.
struct SizeClass {
  std::size_t slot = 0;
  std::vector<void*> free_slots;
  char* next = nullptr;
  std::size_t left = 0;  ///< slots still unused in the newest chunk
};

struct Pools {
  std::mutex mutex;
  std::vector<SizeClass> classes;  ///< a handful of block types: a linear search is enough
  std::vector<void*> chunks;       ///< never freed: blocks may outlive any owner
  std::size_t in_use = 0;          ///< bytes of slots handed out
  SizeClass& of(std::size_t slot) {
    for (auto& c : classes)
      if (c.slot == slot) return c;
    classes.push_back(SizeClass{slot, {}, nullptr, 0});
    return classes.back();
  }
};

// Made once and never destroyed, so that blocks freed during static destruction (a map
// held by a static) still find their pool, and the chunks stay reachable for leak checks.
Pools& pools() {
  static Pools* p = new Pools;
  return *p;
}

}  // namespace

void* allocateBlockMemory(std::size_t bytes) {
  const std::size_t slot = slotBytes(bytes);
  if (slot > kChunkBytes / 4) return ::operator new(bytes);
  Pools& p = pools();
  std::lock_guard<std::mutex> lock(p.mutex);
  SizeClass& c = p.of(slot);
  if (!c.free_slots.empty()) {
    void* m = c.free_slots.back();
    c.free_slots.pop_back();
    SEMESH_UNPOISON(m, slot);
    p.in_use += slot;
    return m;
  }
  if (c.left == 0) {
    void* chunk = std::aligned_alloc(kChunkBytes, kChunkBytes);
    if (!chunk) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(chunk, kChunkBytes, MADV_HUGEPAGE);  // advice only: refused is fine
#endif
    SEMESH_POISON(chunk, kChunkBytes);
    p.chunks.push_back(chunk);
    c.next = static_cast<char*>(chunk);
    c.left = kChunkBytes / slot;
  }
  void* m = c.next;
  c.next += slot;
  --c.left;
  p.in_use += slot;
  SEMESH_UNPOISON(m, slot);
  return m;
}

void releaseBlockMemory(void* memory, std::size_t bytes) noexcept {
  if (!memory) return;
  const std::size_t slot = slotBytes(bytes);
  if (slot > kChunkBytes / 4) {
    ::operator delete(memory);
    return;
  }
  Pools& p = pools();
  std::lock_guard<std::mutex> lock(p.mutex);
  p.in_use -= slot;
  try {
    p.of(slot).free_slots.push_back(memory);
    SEMESH_POISON(memory, slot);
  } catch (...) {
    // Out of memory for the free list itself: the slot is lost to reuse, not to safety.
  }
}

std::size_t blockMemoryReserved() {
  Pools& p = pools();
  std::lock_guard<std::mutex> lock(p.mutex);
  return p.chunks.size() * kChunkBytes;
}

std::size_t blockMemoryInUse() {
  Pools& p = pools();
  std::lock_guard<std::mutex> lock(p.mutex);
  return p.in_use;
}

}  // namespace semesh
