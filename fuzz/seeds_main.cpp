// semesh_fuzz_seeds DIR SOURCE_DIR: writes the seed corpus (scripts/fuzz.sh runs it).
#include <cstdio>
#include <exception>

#include "fuzz_seeds.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: semesh_fuzz_seeds OUT_DIR SOURCE_DIR\n");
    return 2;
  }
  try {
    std::printf("%zu seeds in %s\n", semesh::fuzz::writeSeedCorpus(argv[1], argv[2]), argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semesh_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
