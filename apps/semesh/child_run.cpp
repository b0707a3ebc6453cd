#include "child_run.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>

#include <boost/crc.hpp>
#include <boost/filesystem.hpp>

#include "commands.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

namespace {

/// The runs under way, for interruptChildRuns (a signal handler reads it: fixed size, atomics).
constexpr int kMaxChildren = 1024;
std::atomic<pid_t> g_children[kMaxChildren];

int claimSlot(pid_t pid) {
  for (int k = 0; k < kMaxChildren; ++k) {
    pid_t empty = 0;
    if (g_children[k].compare_exchange_strong(empty, pid)) return k;
  }
  return -1;
}

/// `sh -c cmd` in a process group of its own, so that a terminal's Ctrl-C reaches the
/// runs once, through interruptChildRuns, and not twice (a run aborts on a second one).
/// Returns waitpid's status (-1 when it could not start).
int spawnAndWait(const std::string& cmd) {
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  const int failed = posix_spawn(&pid, "/bin/sh", nullptr, &attr, const_cast<char* const*>(argv), environ);
  posix_spawnattr_destroy(&attr);
  if (failed) return -1;
  const int slot = claimSlot(pid);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (slot >= 0) g_children[slot].store(0);
  return status;
}

}  // namespace

namespace {

std::atomic<bool> g_interrupted{false};

void forwardInterrupt(int) {
  g_interrupted.store(true);
  for (auto& c : g_children)
    if (const pid_t pid = c.load(); pid > 0) kill(pid, SIGINT);
}

}  // namespace

InterruptForwarding::InterruptForwarding() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, forwardInterrupt);
}

InterruptForwarding::~InterruptForwarding() { std::signal(SIGINT, previous_); }

bool InterruptForwarding::requested() { return g_interrupted.load(); }

ChildRun runPipelineChild(const std::string& cwd, const std::string& pipeline, const std::string& out_dir,
                          const std::vector<std::string>& sets) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  // exec: the shell becomes the run, so its exit code (130 after Ctrl-C) is the run's own.
  std::string cmd = "cd " + shellQuote(cwd) + " && exec " + shellQuote(self) + " run " + shellQuote(pipeline) + " --quiet --out " + shellQuote(out_dir);
  for (const auto& s : sets) cmd += " --set " + shellQuote(s);
  cmd += " > " + shellQuote(out_dir + "/run.log") + " 2>&1";
  fs::create_directories(out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  const int status = spawnAndWait(cmd);
  ChildRun r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (status == -1) r.exit_code = 127;
  else if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) r.exit_code = 128 + WTERMSIG(status);
  r.interrupted = r.exit_code == 128 + SIGINT;
  return r;
}

std::string pipelineFilesText(const std::string& pipeline) {
  std::string text = readWholeFile(pipeline);
  // The `base:` line is found as text: a file with ${variables} in flow maps is YAML only
  // once they are expanded.
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("base:", 0) != 0) continue;
    std::string inner = line.substr(5);
    if (const auto hash = inner.find(" #"); hash != std::string::npos) inner.erase(hash);
    const auto b = inner.find_first_not_of(" \t\"'"), e = inner.find_last_not_of(" \t\r\"'");
    if (b == std::string::npos) break;
    const fs::path p(inner.substr(b, e - b + 1));
    text += readWholeFile((p.is_absolute() ? p : fs::path(pipeline).parent_path() / p).string());
    break;
  }
  return text;
}

std::string crcHex(const std::string& text) {
  boost::crc_32_type crc;
  crc.process_bytes(text.data(), text.size());
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08x", crc.checksum());
  return hex;
}

}  // namespace semesh::cli
