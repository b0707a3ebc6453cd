// Output files are written whole or not at all: AtomicFile against a failing disk (a file
// size limit makes writes fail as a full disk does), an abandoned write and a symlink.
#include <csignal>
#include <sys/resource.h>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include "semesh/errors.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/ply.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::readFile;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace fs = boost::filesystem;

namespace {

/// Writes beyond `bytes` fail (EFBIG) while it lives, as on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);  // the write fails instead of the process
    rlimit r = saved_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
};

/// Files in `dir` other than the ones named (leftover temporaries).
std::size_t filesBesides(const std::string& dir, std::size_t expected) {
  std::size_t n = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it) ++n;
  return n - expected;
}

}  // namespace

TEST(AtomicFile, ReplacesTheFileOnlyOnCommit) {
  TempDir d;
  const std::string path = d.file("mesh.ply");
  writeFile(path, "the previous run's mesh");
  {
    AtomicFile f(path);
    f.stream() << "a new mesh";
    EXPECT_EQ(readFile(path), "the previous run's mesh");  // not before the commit
    f.commit();
  }
  EXPECT_EQ(readFile(path), "a new mesh");
  EXPECT_EQ(filesBesides(d.file(""), 1), 0u);
  {
    AtomicFile f(path);
    f.stream() << "half a mesh";
    // An exception, a failed export: the write is abandoned.
  }
  EXPECT_EQ(readFile(path), "a new mesh");
  EXPECT_EQ(filesBesides(d.file(""), 1), 0u);  // and its temporary removed
}

TEST(AtomicFile, AFullDiskLeavesThePreviousFileAndSaysSo) {
  TempDir d;
  const std::string path = d.file("mesh.ply");
  writeFile(path, "the previous run's mesh");
  const std::string big(1 << 20, 'x');
  try {
    const FileSizeLimit limit(64 * 1024);
    AtomicFile f(path);
    f.stream() << big;
    f.commit();
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readFile(path), "the previous run's mesh");
  EXPECT_EQ(filesBesides(d.file(""), 1), 0u);
  // The same through the PLY writer every mesh goes through.
  SemanticMesh mesh;
  mesh.vertices.resize(100000);
  try {
    const FileSizeLimit limit(64 * 1024);
    writeSemanticMeshPly(path, mesh);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.ply"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readFile(path), "the previous run's mesh");
}

TEST(AtomicFile, ASymlinkAtTheTargetIsReplacedNotFollowed) {
  TempDir d;
  writeFile(d.file("victim.txt"), "not ours");
  fs::create_symlink(d.file("victim.txt"), d.file("report.json"));
  writeFileAtomically(d.file("report.json"), "{}\n");
  EXPECT_EQ(readFile(d.file("victim.txt")), "not ours");
  EXPECT_FALSE(fs::is_symlink(d.file("report.json")));
  EXPECT_EQ(readFile(d.file("report.json")), "{}\n");
  // Nor is one planted at the temporary name followed.
  const std::string tmp = AtomicFile::temporaryFor(d.file("mesh.ply"));
  fs::create_symlink(d.file("victim.txt"), tmp);
  writeFileAtomically(d.file("mesh.ply"), "mesh");
  EXPECT_EQ(readFile(d.file("victim.txt")), "not ours");
  EXPECT_EQ(readFile(d.file("mesh.ply")), "mesh");
}
