#pragma once
// Helpers shared by the test suites: temporary folders, files, running the CLI.
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

namespace semesh::test {

/// A fresh folder under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  TempDir() {
    path_ = boost::filesystem::temp_directory_path() / boost::filesystem::unique_path("semesh-test-%%%%-%%%%-%%%%");
    boost::filesystem::create_directories(path_);
  }
  ~TempDir() {
    boost::system::error_code ec;
    boost::filesystem::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  boost::filesystem::path path_;
};

inline void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command, capturing its output and exit code.
inline CommandResult runCommand(const std::string& cmd) {
  CommandResult r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof(buf), pipe)) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

/// A Python that imports `module` (numpy, open3d: the independent references): the one on
/// PATH, else Debian's (a pyenv python3 first on PATH lacks Debian's python3-* packages).
inline std::string pythonWith(const std::string& module) {
  for (const std::string py : {"python3", "/usr/bin/python3"})
    if (runCommand(py + " -c 'import " + module + "'").exit_code == 0) return py;
  ADD_FAILURE() << "no python3 with " << module << " (Debian's python3-" << module << "; scripts/deps.sh installs it)";
  return "python3";
}

/// Path of a file in ../shared/data; fails the test when the folder is missing.
inline std::string sharedData(const std::string& rel) {
  const std::string p = std::string(SEMESH_SHARED_DIR) + "/data/" + rel;
  EXPECT_TRUE(boost::filesystem::exists(p)) << "missing shared test data: " << p
                                            << " (the tests expect ../shared beside the checkout)";
  return p;
}

}  // namespace semesh::test
