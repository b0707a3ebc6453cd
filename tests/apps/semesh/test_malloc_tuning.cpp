// The semesh command sets glibc's malloc up for a run (semesh/util/malloc_tuning.hpp):
// huge pages where the kernel has them, which takes a restart of the program with
// GLIBC_TUNABLES set. The run says what it got in report.json; a user's own settings are
// left alone, and the programs semesh starts (here: the runs of `semesh batch`) get the
// user's environment, not semesh's tunables.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "test_support.hpp"

using namespace semesh::test;  // cli, kLidarOnlyPipeline, runCommand, TempDir, readFile, writeFile

namespace {

/// What a run on this machine should report, read independently of semesh.
std::string expectedSettings() {
#if defined(__SANITIZE_ADDRESS__)
  return "the sanitizer's allocator";
#endif
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  const bool huge = std::getline(f, modes) && modes.find("[never]") == std::string::npos;
  return huge ? "huge pages" : "freed memory kept";
}

nlohmann::json reportOf(const std::string& out) { return nlohmann::json::parse(readFile(out + "/report.json")); }

}  // namespace

TEST(MallocTuning, TheRunSaysWhatItGotUserSettingsStayAndChildrenGetTheUsersEnvironment) {
  TempDir d;
  const auto sim = runCommand(cli("sim --duration 1 --beams 16 --columns 256 --cameras 0 --seed 5 --out " + d.file("rec")));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  writeFile(d.file("p.yaml"), kLidarOnlyPipeline);
  const std::string run = "run " + d.file("p.yaml") + " --quiet --set vars.recording=" + d.file("rec") + " --out ";

  const auto tuned = runCommand(cli(run + d.file("tuned")));
  ASSERT_EQ(tuned.exit_code, 0) << tuned.output;
  const auto report = reportOf(d.file("tuned"));
  EXPECT_EQ(report["malloc"], expectedSettings());
  EXPECT_GT(report["page_faults"].get<long long>(), 0);

  // A user's own malloc settings are theirs: no restart, nothing changed.
  const auto own = runCommand("GLIBC_TUNABLES=glibc.malloc.perturb=0 " + cli(run + d.file("own")));
  ASSERT_EQ(own.exit_code, 0) << own.output;
  EXPECT_EQ(reportOf(d.file("own"))["malloc"], "your settings");

  // The batch's run is a program semesh starts: had it inherited semesh's GLIBC_TUNABLES,
  // it would take them for the user's and report "your settings".
  writeFile(d.file("list.txt"), "rec\n");
  const auto batch = runCommand(cli("batch " + d.file("list.txt") + " --pipeline " + d.file("p.yaml") + " --out " + d.file("batch")));
  ASSERT_EQ(batch.exit_code, 0) << batch.output;
  EXPECT_EQ(reportOf(d.file("batch/rec"))["malloc"], expectedSettings());
}
