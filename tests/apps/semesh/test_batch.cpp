// `semesh batch LIST`: one pipeline over many recordings, as a user runs it: each run the
// same as `semesh run` with the recording's path, a table of the runs, reuse of finished
// runs, failures and Ctrl-C reported per run, and bad lists named with file and line.
#include <csignal>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "test_support.hpp"

using semesh::test::cli;
using semesh::test::kLidarOnlyPipeline;
using semesh::test::readFile;
using semesh::test::runCommand;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

/// Two short recordings, a/rec and b/rec, under `d`.
void simulateTwo(const TempDir& d) {
  for (const char* r : {"a", "b"}) {
    const auto sim = runCommand(cli(std::string("sim --duration 2 --beams 16 --columns 256 --cameras 0 --seed ") + (r[0] == 'a' ? "3" : "4") +
                                    " --out " + d.file(std::string(r) + "/rec")));
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
}

std::size_t lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST(Batch, EachRunIsTheRunOfItsRecordingAndFinishedRunsAreReused) {
  TempDir d;
  simulateTwo(d);
  writeFile(d.file("p.yaml"), kLidarOnlyPipeline);
  // A text list, paths relative to it: the runs are named a_rec and b_rec (rec alone is not unique).
  writeFile(d.file("season.txt"), "# two recordings\na/rec\nb/rec   # the second\n\n");
  const std::string batch = cli("batch " + d.file("season.txt") + " --pipeline " + d.file("p.yaml") + " --out " + d.file("out"));
  const auto first = runCommand(batch);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("ran 2, reused 0, failed 0"), std::string::npos) << first.output;
  const std::string csv = readFile(d.file("out/batch.csv"));
  EXPECT_EQ(lines(csv), 3u) << csv;  // header + 2 runs
  EXPECT_NE(csv.find("a_rec,\"" + d.file("a/rec") + "\",done,"), std::string::npos) << csv;
  const std::string md = readFile(d.file("out/batch.md"));
  EXPECT_NE(md.find("| b_rec | done |"), std::string::npos) << md;
  EXPECT_NE(md.find("2 of 2 runs done, 0 failed"), std::string::npos) << md;
  // Each run is what `semesh run` makes of that recording: the same mesh, byte for byte.
  for (const char* r : {"a", "b"}) {
    const std::string direct = d.file(std::string("direct_") + r);
    const auto run = runCommand(cli("run " + d.file("p.yaml") + " --quiet --set vars.recording=" + d.file(std::string(r) + "/rec") + " --out " + direct));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const std::string mesh = readFile(direct + "/mesh.ply");
    EXPECT_GT(mesh.size(), 10000u);
    EXPECT_TRUE(mesh == readFile(d.file(std::string("out/") + r + "_rec/mesh.ply"))) << r;
  }
  // Again: nothing runs. A recording replaced in place runs again; so does every run when
  // the settings change.
  const auto again = runCommand(batch);
  EXPECT_NE(again.output.find("ran 0, reused 2, failed 0"), std::string::npos) << again.output;
  boost::filesystem::last_write_time(d.file("b/rec/recording.bag"), boost::filesystem::last_write_time(d.file("b/rec/recording.bag")) + 10);
  const auto replaced = runCommand(batch);
  EXPECT_NE(replaced.output.find("ran 1, reused 1, failed 0"), std::string::npos) << replaced.output;
  const auto changed = runCommand(batch + " --set map.voxel_size=0.25");
  EXPECT_NE(changed.output.find("ran 2, reused 0, failed 0"), std::string::npos) << changed.output;
}

TEST(Batch, AFailedRunIsReportedAndTheOthersStillRun) {
  TempDir d;
  simulateTwo(d);
  writeFile(d.file("p.yaml"), kLidarOnlyPipeline);
  boost::filesystem::create_directories(d.file("empty"));
  writeFile(d.file("list.yaml"),
            "pipeline: p.yaml\n"
            "recordings:\n"
            "  - a/rec\n"
            "  - {name: hollow, path: empty}\n"
            "  - {name: second, path: b/rec, set: [map.voxel_size=0.25]}\n");
  const auto r = runCommand(cli("batch " + d.file("list.yaml") + " --out " + d.file("out") + " --jobs 2"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("hollow: FAILED: semesh run failed (exit 2), see " + d.file("out/hollow/run.log")), std::string::npos) << r.output;
  EXPECT_NE(readFile(d.file("out/hollow/run.log")).find("lidar_imu.yaml: error: cannot open the file"), std::string::npos);
  const std::string md = readFile(d.file("out/batch.md"));
  EXPECT_NE(md.find("| rec | done |"), std::string::npos) << md;
  EXPECT_NE(md.find("| second | done |"), std::string::npos) << md;
  EXPECT_NE(md.find("| hollow | failed: semesh run failed"), std::string::npos) << md;
  EXPECT_NE(md.find("2 of 3 runs done, 1 failed"), std::string::npos) << md;
}

TEST(Batch, BadListsAreNamedWithFileAndLine) {
  TempDir d;
  writeFile(d.file("p.yaml"), kLidarOnlyPipeline);
  boost::filesystem::create_directories(d.file("r1"));
  writeFile(d.file("no_pipeline.txt"), "r1\n");
  auto fails = [&](const std::string& args, const std::string& message) {
    const auto r = runCommand(cli("batch " + args + " --out " + d.file("out")));
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
    EXPECT_FALSE(boost::filesystem::exists(d.file("out"))) << args << ": nothing may run";
  };
  fails(d.file("no_pipeline.txt"), "no_pipeline.txt: error: names no pipeline: give --pipeline");
  writeFile(d.file("missing.txt"), "r1\n# a comment\nr2\n");
  fails(d.file("missing.txt") + " --pipeline " + d.file("p.yaml"), "missing.txt:3: error: no such recording: " + d.file("r2"));
  writeFile(d.file("twice.yaml"), "pipeline: p.yaml\nrecordings: [r1, r1]\n");
  fails(d.file("twice.yaml"), "is listed twice");
  writeFile(d.file("typo.yaml"), "pipeline: p.yaml\nrecordngs: [r1]\n");
  fails(d.file("typo.yaml"), "typo.yaml:2:1: error: unknown key 'recordngs'");
  writeFile(d.file("names.yaml"), "pipeline: p.yaml\nrecordings:\n  - {name: x, path: r1}\n  - {name: x, set: [source.path=r1/other.bag]}\n");
  fails(d.file("names.yaml"), "names.yaml:4: error: two runs are named 'x'");
  // A pipeline without the variable: every run would read the same recording.
  writeFile(d.file("fixed.yaml"), "source: {plugin: test_source, scans: 2}\nodometry: {plugin: test_odometry}\n");
  fails(d.file("no_pipeline.txt") + " --pipeline " + d.file("fixed.yaml"), "has no variable 'recording'");
  // A misspelt setting fails before anything runs, with the run named.
  fails(d.file("no_pipeline.txt") + " --pipeline " + d.file("p.yaml") + " --set map.voxl_size=0.1", "(run 'r1' of ");
}

TEST(Batch, CtrlCStopsTheRunUnderWayWhichWritesWhatItBuilt) {
  TempDir d;
  // A slow test source (100 scans, 50 ms each) on two "recordings" the pipeline only names.
  writeFile(d.file("slow.yaml"),
            "vars: {recording: nowhere}\n"
            "description: ${recording}\n"
            "source: {plugin: test_source, scans: 100, sleep_ms: 50}\n"
            "odometry: {plugin: test_odometry}\n"
            "exporters: [{plugin: test_exporter}]\n");
  for (const char* r : {"r1", "r2"}) boost::filesystem::create_directories(d.file(r));
  writeFile(d.file("list.txt"), "r1\nr2\n");
  std::vector<std::string> args{SEMESH_CLI, "batch", d.file("list.txt"), "--pipeline", d.file("slow.yaml"), "--out", d.file("out")};
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setenv("SEMESH_PLUGIN_PATH", SEMESH_TEST_PLUGIN_DIR, 1);
    const int null_fd = open("/dev/null", O_WRONLY);
    dup2(null_fd, 1);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(SEMESH_CLI, argv.data());
    _exit(127);
  }
  // Once the first run is under way (its folder exists) and has had time to start.
  for (int k = 0; k < 300 && !boost::filesystem::exists(d.file("out/r1")); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGINT);  // to the batch alone, as a terminal's Ctrl-C reaches it: it passes it on
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string exported = readFile(d.file("out/r1/test_export.txt"));
  EXPECT_EQ(exported.rfind("poses ", 0), 0u) << exported;
  EXPECT_NE(exported, "poses 100\n") << "the run was not stopped";
  EXPECT_NE(readFile(d.file("out/r1/report.json")).find("\"interrupted\": true"), std::string::npos);
  EXPECT_FALSE(boost::filesystem::exists(d.file("out/r2"))) << "a run started after Ctrl-C";
  const std::string md = readFile(d.file("out/batch.md"));
  EXPECT_NE(md.find("| r1 | interrupted: stopped by Ctrl-C"), std::string::npos) << md;
  EXPECT_NE(md.find("| r2 | interrupted: not started"), std::string::npos) << md;
  // The next batch runs both: the stopped run is not taken for a finished one.
  const auto resumed = runCommand(cli("batch " + d.file("list.txt") + " --pipeline " + d.file("slow.yaml") + " --out " + d.file("out")));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("ran 2, reused 0, failed 0"), std::string::npos) << resumed.output;
  EXPECT_EQ(readFile(d.file("out/r1/test_export.txt")), "poses 100\n");
}
