// The semesh command's behaviour as a user sees it: exit codes and messages.
#include <csignal>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "test_support.hpp"

using semesh::test::cli;
using semesh::test::runCommand;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

const char* kPipeline =
    "name: cli-test\n"
    "source: {plugin: test_source, scans: 4}\n"
    "odometry: {plugin: test_odometry}\n"
    "exporters: [{plugin: test_exporter}]\n";

/// Starts `semesh run PIPELINE --out OUT --quiet` with a slow 200-scan test source and
/// `extra` arguments in the background; returns its pid (-1 on failure).
pid_t startSlowRun(const std::string& pipeline, const std::string& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{SEMESH_CLI, "run", pipeline, "--out", out, "--quiet", "--set", "source.scans=200", "--set", "source.sleep_ms=50"};
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setenv("SEMESH_PLUGIN_PATH", SEMESH_TEST_PLUGIN_DIR, 1);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(SEMESH_CLI, argv.data());
    _exit(127);
  }
  return pid;
}

/// Sends `sig` to a run and returns its exit code (-1 if it did not exit normally).
int stopRun(pid_t pid, int sig) {
  kill(pid, sig);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// startSlowRun, then `sig` after 1.5 s; the exit code.
int runAndInterrupt(const std::string& pipeline, const std::string& out, const std::vector<std::string>& extra = {}, int sig = SIGINT) {
  const pid_t pid = startSlowRun(pipeline, out, extra);
  if (pid < 0) return -1;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  return stopRun(pid, sig);
}

}  // namespace

TEST(Cli, UsageAndUnknownCommandsExitWithTwo) {
  EXPECT_EQ(runCommand(cli("")).exit_code, 2);
  const auto help = runCommand(cli("--help"));
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("run PIPELINE.yaml [--set stage.key=value]"), std::string::npos);
  const auto bad = runCommand(cli("frobnicate"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("unknown command 'frobnicate'"), std::string::npos);
  EXPECT_EQ(runCommand(cli("run")).exit_code, 2);
  EXPECT_EQ(runCommand(cli("run p.yaml --bogus")).exit_code, 2);
}

TEST(Cli, TheTopLevelHelpNamesEveryCommandAndSubcommand) {
  const auto help = runCommand(cli("--help"));
  ASSERT_EQ(help.exit_code, 0);
  for (const char* c : {"run PIPELINE", "validate PIPELINE", "plugins [NAME]", "sim [", "eval traj", "eval labels", "eval mesh",
                        "eval uncertainty", "eval panoptic", "ablate GRID", "batch LIST", "remesh MAP", "view FILE", "bench integrate|mesh|uncertainty|pipeline|export"})
    EXPECT_NE(help.output.find(c), std::string::npos) << c << "\n" << help.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* c : {"run", "validate", "plugins", "sim", "eval", "eval traj", "eval labels", "eval mesh", "eval uncertainty", "eval panoptic", "ablate",
                        "batch", "remesh", "view", "bench", "bench integrate", "bench mesh", "bench uncertainty", "bench pipeline",
                        "bench export"}) {
    const auto r = runCommand(cli(std::string(c) + " --help"));
    EXPECT_EQ(r.exit_code, 0) << c << ": " << r.output;
    EXPECT_NE(r.output.find("Usage:"), std::string::npos) << c << ": " << r.output;
  }
}

TEST(Cli, ABadOptionValueExitsWithTwoAndNamesTheOption) {
  TempDir d;
  writeFile(d.file("m.ply"), "not a ply\n");
  struct Case {
    std::string args, option;
  };
  const std::vector<Case> cases = {
      {"bench integrate --scans abc", "--scans"},
      {"bench integrate --bogus", "--bogus"},
      {"bench integrate --voxel 0.1,nan", "--voxel"},
      {"bench mesh --beams 33", "--beams"},
      {"bench pipeline --beams 32,33", "--beams"},
      {"bench pipeline --runs 0", "--runs"},
      {"bench pipeline --duration nan", "--duration"},
      {"bench export --voxel nan", "--voxel"},
      {"eval mesh --mesh m.ply --gt g.ply --samples abc", "--samples"},
      {"eval mesh --mesh m.ply --gt g.ply --tau abc", "--tau"},
      {"eval mesh --mesh m.ply --gt g.ply --tau nan", "--tau"},
      {"eval traj --est a.tum --gt b.tum --max-diff abc", "--max-diff"},
      {"eval uncertainty --mesh m.ply --gt-mesh g.ply --radius inf", "--radius"},
      {"eval panoptic --mesh m.ply --gt g.ply --density nan", "--density"},
      {"eval panoptic --mesh m.ply --gt g.ply --iou 0.3", "--iou"},
      {"sim --duration nan --out " + d.file("x"), "--duration"},
      {"sim --speed nan --out " + d.file("x"), "--speed"},
      {"sim --seed 1.5 --out " + d.file("x"), "--seed"},
      {"sim --beams 33 --out " + d.file("x"), "--beams"},
      {"sim --image-format png --out " + d.file("x"), "--image-format"},
      {"run p.yaml --save-map-every 0", "--save-map-every"},
      {"view m.ply --tau-sem nan", "--tau-sem"},
      {"ablate grid.yaml --jobs -1", "--jobs"},
  };
  for (const Case& c : cases) {
    const auto r = runCommand("cd '" + d.str() + "' && " + cli(c.args));
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.option), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(boost::filesystem::exists(d.file("x"))) << c.args;
  }
}

TEST(Cli, PluginsListsEveryStageAndOnePluginsParameters) {
  const auto all = runCommand(cli("plugins"));
  EXPECT_EQ(all.exit_code, 0);
  EXPECT_NE(all.output.find("data source ('source'):"), std::string::npos) << all.output;
  EXPECT_NE(all.output.find("test_source - synthetic events for framework tests"), std::string::npos) << all.output;
  EXPECT_NE(all.output.find("test_wrong_abi"), std::string::npos) << all.output;  // listed as unusable
  const auto one = runCommand(cli("plugins test_source"));
  EXPECT_EQ(one.exit_code, 0);
  EXPECT_NE(one.output.find("scans (int) = 5  range [0"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("number of LiDAR scans"), std::string::npos) << one.output;
  const auto none = runCommand(cli("plugins test_sourc"));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.output.find("did you mean 'test_source'"), std::string::npos) << none.output;
}

TEST(Cli, ValidateAcceptsAGoodPipelineAndNamesATypo) {
  TempDir d;
  writeFile(d.file("good.yaml"), kPipeline);
  const auto ok = runCommand(cli("validate " + d.file("good.yaml")));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find(": ok"), std::string::npos);
  writeFile(d.file("typo.yaml"), "name: x\nsource:\n  plugin: test_source\n  scns: 4\nodometry: {plugin: test_odometry}\n");
  const auto typo = runCommand(cli("validate " + d.file("typo.yaml")));
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.output.find(d.file("typo.yaml") + ":4:9: error: unknown key 'source.scns' (did you mean 'scans'?)"), std::string::npos)
      << typo.output;
  const auto set = runCommand(cli("validate " + d.file("good.yaml") + " --set source.scans=-1"));
  EXPECT_EQ(set.exit_code, 2);
  EXPECT_NE(set.output.find("--set source.scans=-1"), std::string::npos) << set.output;
}

TEST(Cli, DatasetConfigsAreValidUpToTheRecordingTheUserBrings) {
  // Everything in the shipped dataset pipelines checks out (plugins, parameters, the
  // converted calibration); what stops them is the bag, which is not shipped.
  for (const char* name : {"ntu_viral", "oxford_spires"}) {
    const std::string file = std::string(SEMESH_SOURCE_DIR) + "/configs/" + name + ".yaml";
    const auto r = runCommand(std::string("'") + SEMESH_CLI + "' validate '" + file + "'");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(file + ":"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("error: 'source.path': no such file"), std::string::npos) << r.output;
  }
}

TEST(Cli, RunSucceedsFailsOnBadDataAndWritesTheReport) {
  TempDir d;
  writeFile(d.file("p.yaml"), kPipeline);
  const auto ok = runCommand(cli("run " + d.file("p.yaml") + " --out " + d.file("out")));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("real-time factor"), std::string::npos) << ok.output;
  EXPECT_EQ(ok.output.find("time per stage ("), std::string::npos) << ok.output;
  EXPECT_TRUE(boost::filesystem::exists(d.file("out/report.json")));
  const auto verbose = runCommand(cli("run " + d.file("p.yaml") + " --out " + d.file("verbose") + " --verbose"));
  EXPECT_EQ(verbose.exit_code, 0) << verbose.output;
  EXPECT_NE(verbose.output.find("time per stage ("), std::string::npos) << verbose.output;
  EXPECT_NE(verbose.output.find("time per scan ("), std::string::npos) << verbose.output;
  const auto bad = runCommand(cli("run " + d.file("p.yaml") + " --out " + d.file("bad") + " --set source.fail_at_scan=2"));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("simulated unreadable message at scan 2"), std::string::npos) << bad.output;
  EXPECT_TRUE(boost::filesystem::exists(d.file("bad/test_export.txt")));
}

TEST(Cli, CtrlCFinishesTheScanExportsAndExitsNonZero) {
  TempDir d;
  writeFile(d.file("p.yaml"), kPipeline);
  const std::string out = d.file("out");
  EXPECT_EQ(runAndInterrupt(d.file("p.yaml"), out), 130);
  const std::string exported = semesh::test::readFile(out + "/test_export.txt");
  EXPECT_EQ(exported.rfind("poses ", 0), 0u) << exported;
  EXPECT_NE(exported, "poses 200\n");
  EXPECT_NE(semesh::test::readFile(out + "/report.json").find("\"interrupted\": true"), std::string::npos);
}

TEST(Cli, TermAndHangupStopTheRunLikeCtrlC) {
  // What a scheduler, `timeout` or a closed terminal sends: the scan is finished, what was
  // built is exported, and the exit code is 128 + the signal, as a shell reports it.
  for (int sig : {SIGTERM, SIGHUP}) {
    TempDir d;
    writeFile(d.file("p.yaml"), kPipeline);
    const std::string out = d.file("out");
    EXPECT_EQ(runAndInterrupt(d.file("p.yaml"), out, {}, sig), 128 + sig) << sig;
    const std::string exported = semesh::test::readFile(out + "/test_export.txt");
    EXPECT_EQ(exported.rfind("poses ", 0), 0u) << sig << ": " << exported;
    EXPECT_NE(exported, "poses 200\n");
    EXPECT_NE(semesh::test::readFile(out + "/report.json").find("\"interrupted\": true"), std::string::npos) << sig;
  }
}

TEST(Cli, ARunThatIntegratesNothingLeavesThePreviousOutputs) {
  TempDir d;
  writeFile(d.file("p.yaml"), kPipeline);
  const std::string out = d.file("out");
  ASSERT_EQ(runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet")).exit_code, 0);
  const std::string good = semesh::test::readFile(out + "/test_export.txt"), trajectory = semesh::test::readFile(out + "/trajectory.tum");
  ASSERT_EQ(good, "poses 4\n");
  // Unreadable from the first scan on, then a recording without scans: exit 1, outputs kept.
  for (const char* set : {"source.fail_at_scan=0", "source.scans=0"}) {
    const auto r = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet --set " + set));
    EXPECT_EQ(r.exit_code, 1) << set << ": " << r.output;
    EXPECT_NE(r.output.find("were left as they were"), std::string::npos) << r.output;
    EXPECT_EQ(semesh::test::readFile(out + "/test_export.txt"), good) << set;
    EXPECT_EQ(semesh::test::readFile(out + "/trajectory.tum"), trajectory) << set;
    EXPECT_NE(semesh::test::readFile(out + "/report.json").find("\"failed\": true"), std::string::npos) << set;
  }
}

TEST(Cli, ALoadMapRunThatAddsNothingLeavesTheMapAndTheOutputs) {
  // It used to export an empty mesh over the loaded map's surface ("no surface").
  TempDir d;
  writeFile(d.file("p.yaml"),
            "name: load-map-test\n"
            "source: {plugin: test_source, scans: 4, mode: box}\n"
            "odometry: {plugin: test_odometry}\n"
            "integrator: {plugin: semantic_tsdf, semantics: false}\n"
            "mesher: {plugin: marching_cubes}\n"
            "exporters: [{plugin: ply}]\n");
  const std::string out = d.file("out"), map = d.file("map.smap");
  const auto first = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet --save-map " + map));
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::string mesh = semesh::test::readFile(out + "/mesh.ply"), saved = semesh::test::readFile(map);
  ASSERT_GT(mesh.size(), 1000u);
  const auto empty = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet --load-map " + map + " --save-map " + map +
                                    " --set source.scans=0"));
  EXPECT_EQ(empty.exit_code, 1) << empty.output;
  EXPECT_NE(empty.output.find("were left as they were"), std::string::npos) << empty.output;
  EXPECT_EQ(semesh::test::readFile(out + "/mesh.ply"), mesh);
  EXPECT_EQ(semesh::test::readFile(map), saved);
  const std::string report = semesh::test::readFile(out + "/report.json");
  EXPECT_NE(report.find("\"map_loaded\""), std::string::npos) << report;
  EXPECT_EQ(report.find("\"map_saved\""), std::string::npos) << report;
}

TEST(Cli, ASecondRunIntoTheSameFolderIsRefused) {
  TempDir d;
  writeFile(d.file("p.yaml"), kPipeline);
  const std::string out = d.file("out");
  const pid_t first = startSlowRun(d.file("p.yaml"), out);
  ASSERT_GT(first, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  const auto second = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet"));
  EXPECT_EQ(second.exit_code, 2) << second.output;
  EXPECT_NE(second.output.find("another semesh run (pid " + std::to_string(first) + ") is writing to " + out), std::string::npos)
      << second.output;
  EXPECT_EQ(stopRun(first, SIGINT), 130);
  // Its lock went with it: the folder takes a new run.
  const auto third = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --quiet"));
  EXPECT_EQ(third.exit_code, 0) << third.output;
}

TEST(Cli, CtrlCAlsoSavesTheMap) {
  TempDir d;
  writeFile(d.file("p.yaml"), std::string(kPipeline) + "integrator: {plugin: semantic_tsdf, semantics: false}\n");
  const std::string out = d.file("out"), map = d.file("saved/map.smap");
  EXPECT_EQ(runAndInterrupt(d.file("p.yaml"), out, {"--save-map", map, "--save-map-every", "5"}), 130);
  const std::string report = semesh::test::readFile(out + "/report.json");
  EXPECT_NE(report.find("\"map_saved\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"map.periodic_saves\""), std::string::npos) << report;
  const auto check = runCommand(cli("remesh " + map + " --out " + d.file("re")));
  EXPECT_EQ(check.exit_code, 0) << check.output;  // the file is whole: it loads
  for (boost::filesystem::directory_iterator it(d.file("saved")), end; it != end; ++it)  // no temporary left behind
    EXPECT_EQ(it->path().filename().string().find(".partial"), std::string::npos) << it->path();
  const auto bad = runCommand(cli("run " + d.file("p.yaml") + " --out " + out + " --save-map-every 3"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--save-map-every needs --save-map"), std::string::npos) << bad.output;
}

TEST(Cli, EvalTrajReadsKittiPosesWithTheirTimes) {
  TempDir d;
  // Three poses along x, as TUM and as KITTI (3x4 row-major) with KITTI's times.txt.
  std::string tum, kitti, times;
  for (int i = 0; i < 3; ++i) {
    const std::string t = std::to_string(10 + i), x = std::to_string(i);
    tum += t + " " + x + " 0 0 0 0 0 1\n";
    kitti += "1 0 0 " + x + " 0 1 0 0 0 0 1 0\n";
    times += t + "\n";
  }
  writeFile(d.file("gt.tum"), tum);
  writeFile(d.file("est.txt"), kitti);
  writeFile(d.file("times.txt"), times);
  const auto ok = runCommand(cli("eval traj --est " + d.file("est.txt") + " --est-times " + d.file("times.txt") + " --gt " + d.file("gt.tum") +
                                 " --json " + d.file("m.json")));
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(semesh::test::readFile(d.file("m.json")).find("\"ate_rmse_m\": 0.0"), std::string::npos) << semesh::test::readFile(d.file("m.json"));
  // Without the times: an error that names the file and the option (not "quaternion is not unit length").
  const auto missing = runCommand(cli("eval traj --est " + d.file("est.txt") + " --gt " + d.file("gt.tum")));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("est.txt"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("--est-times"), std::string::npos) << missing.output;
}

