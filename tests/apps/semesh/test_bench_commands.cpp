// `semesh bench pipeline` and `semesh bench export` on tiny inputs: what they measure is
// there and adds up. (Their figures are benchmarks, not asserted: docs/benchmarks.md.)
#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using semesh::test::readFile;
using semesh::test::runCommand;
using semesh::test::TempDir;

namespace {

std::string cli(const std::string& args) {
  return std::string("cd '") + SEMESH_SOURCE_DIR + "' && SEMESH_PLUGIN_PATH='" + SEMESH_TEST_PLUGIN_DIR + "' '" + SEMESH_CLI + "' " + args;
}

}  // namespace

TEST(BenchCommands, PipelineReportsTheRealTimeFactorStagesAndThreads) {
  TempDir d;
  const auto r = runCommand(cli("bench pipeline --beams 16 --duration 2 --runs 2 --work '" + d.str() + "' --json '" + d.file("p.json") + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line : {"real-time factor", "critical path", "bound by", "threads", "stage seconds", "ms per scan"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  const auto j = nlohmann::json::parse(readFile(d.file("p.json")));
  ASSERT_EQ(j.size(), 1u);
  const auto& row = j[0];
  EXPECT_EQ(row["beams"], 16);
  EXPECT_EQ(row["wall_s_runs"].size(), 2u);
  EXPECT_NEAR(row["real_time_factor"].get<double>(), row["recording_s"].get<double>() / row["wall_s"].get<double>(), 1e-9);
  // The threads' CPU adds up to the process's (the TBB workers are the rest).
  const auto& th = row["threads"];
  const double sum = th["main"]["cpu_s"].get<double>() + th["map"]["cpu_s"].get<double>() + th["reader"]["cpu_s"].get<double>() +
                     th["workers_cpu_s"].get<double>();
  EXPECT_NEAR(sum, th["process_cpu_s"].get<double>(), 0.05 * th["process_cpu_s"].get<double>() + 0.02);
  EXPECT_GT(th["main"]["cpu_s"].get<double>(), 0);
  EXPECT_GT(th["reader"]["cpu_s"].get<double>(), 0);
  for (const char* stage : {"source", "odometry", "transfer", "integrator", "exporters"})
    EXPECT_TRUE(row["stage_seconds"].contains(stage)) << stage;
  // The simulated recording is kept for the next run.
  EXPECT_TRUE(boost::filesystem::exists(d.file("hall_16x1024_2s_seed11/recording.json")));
}

TEST(BenchCommands, ExportWritesEveryExporterAndReportsItsThroughput) {
  TempDir d;
  const auto r = runCommand(cli("bench export --beams 16 --scans 3 --runs 1 --work '" + d.str() + "' --json '" + d.file("e.json") + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(readFile(d.file("e.json")));
  EXPECT_GT(j["faces"].get<int>(), 100);
  ASSERT_EQ(j["exporters"].size(), 4u);
  double usda_mb = 0;
  for (const auto& e : j["exporters"]) {
    EXPECT_GT(e["mb"].get<double>(), 0) << e.dump();
    EXPECT_NEAR(e["mb_per_s"].get<double>(), e["mb"].get<double>() / e["seconds"].get<double>(), 1e-6 * e["mb_per_s"].get<double>());
    if (e["exporter"] == "usd (.usda)") usda_mb = e["mb"].get<double>();
    if (e["exporter"] == "usd (.usda + .usdz)") {
      EXPECT_GT(e["mb"].get<double>(), 1.9 * usda_mb) << "the .usdz holds the layer again";
    }
  }
  EXPECT_TRUE(boost::filesystem::exists(d.file("case0/mesh.ply")));
}
