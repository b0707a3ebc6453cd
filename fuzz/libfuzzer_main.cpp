// One libFuzzer executable per target: SEMESH_FUZZ_TARGET names it (see fuzz_targets.hpp).
#include <cstdio>
#include <cstdlib>

#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const semesh::fuzz::FuzzTarget* target = [] {
    const semesh::fuzz::FuzzTarget* t = semesh::fuzz::findTarget(SEMESH_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "no fuzz target named %s\n", SEMESH_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  target->run(data, size);
  return 0;
}
