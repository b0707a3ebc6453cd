// Every fuzz target on its seed corpus (made from the simulator) and on every finding kept
// under tests/fuzz_regressions/<target>/: each input is parsed or rejected with a clear
// error, never a crash (under the sanitizer build, never a memory error either).
#include <gtest/gtest.h>

#include <boost/filesystem.hpp>

#include "fuzz_seeds.hpp"
#include "fuzz_targets.hpp"
#include "test_support.hpp"

using namespace semesh;
namespace fs = boost::filesystem;

namespace {

std::size_t replayFolder(const fs::path& root) {
  std::size_t inputs = 0;
  if (!fs::exists(root)) return 0;
  for (fs::directory_iterator t(root), end; t != end; ++t) {
    if (!fs::is_directory(t->path())) continue;
    const fuzz::FuzzTarget* target = fuzz::findTarget(t->path().filename().string());
    EXPECT_NE(target, nullptr) << "no fuzz target for folder " << t->path();
    if (!target) continue;
    for (fs::directory_iterator f(t->path()); f != end; ++f) {
      const std::string bytes = test::readFile(f->path().string());
      SCOPED_TRACE(f->path().string());
      EXPECT_NO_THROW(target->run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      ++inputs;
    }
  }
  return inputs;
}

}  // namespace

TEST(FuzzRegressions, SeedCorpusFromTheSimulatorRunsThroughEveryTarget) {
  test::TempDir d;
  fuzz::writeSeedCorpus(d.str(), SEMESH_SOURCE_DIR);
  for (const fuzz::FuzzTarget& t : fuzz::fuzzTargets()) {
    const fs::path dir = fs::path(d.str()) / t.name;
    ASSERT_TRUE(fs::exists(dir)) << t.name;
    EXPECT_GE(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1) << t.name << " has no seed";
  }
  EXPECT_GE(replayFolder(d.str()), 20u);
}

TEST(FuzzRegressions, KeptFindingsStayFixed) {
  const fs::path root = fs::path(SEMESH_SOURCE_DIR) / "tests" / "fuzz_regressions";
  replayFolder(root);
  // Bytes that once were problems for hand-written parsers, kept as a baseline.
  for (const fuzz::FuzzTarget& t : fuzz::fuzzTargets())
    for (const std::string& bytes : {std::string(), std::string("\0", 1), std::string(1 << 16, '\xff'), std::string("ply\nformat")}) {
      SCOPED_TRACE(t.name);
      EXPECT_NO_THROW(t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    }
}
