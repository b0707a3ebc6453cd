// The optimised strategies held against the plain reference integration
// (reference_integration.hpp, `strategy: reference`), voxel by voxel, on simulated scans
// of the hall with their exact labels.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "semesh/bench/bench_support.hpp"
#include "stage_factory.hpp"

using namespace semesh;

namespace {

const std::vector<cli::BenchScan>& hallScans() {
  static const std::vector<cli::BenchScan> scans = cli::simulateBenchScans(32, 512, 8, 3);
  return scans;
}

SemanticMap integrateHall(const std::string& params) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", params);
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  for (const cli::BenchScan& s : hallScans()) {
    BlockIndexSet changed;
    tsdf->integrate(s.points, s.T_W_L, map, changed);
  }
  return map;
}

struct Comparison {
  std::size_t observed_both = 0, observed_one = 0;  ///< voxels with weight > 0
  std::size_t sdf_off = 0, weight_off = 0, label_off = 0, histogram_off = 0;
  double max_sdf_diff = 0, max_weight_ratio_diff = 0;
  std::vector<double> sdf_diffs;
};

/// Every voxel of either map: observed in both, or in one only; where in both, how far
/// apart the two are.
Comparison compare(const SemanticMap& a, const SemanticMap& b, double sdf_tol, double weight_tol) {
  Comparison c;
  auto visit = [&](const SemanticMap& x, const SemanticMap& y, bool first) {
    for (const BlockIndex& bi : x.blockIndices()) {
      const SemanticMap::Block& bx = *x.find(bi);
      const SemanticMap::Block* by = y.find(bi);
      for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
        const SemanticVoxel& vx = bx.voxels[static_cast<std::size_t>(i)];
        const SemanticVoxel* vy = by ? &by->voxels[static_cast<std::size_t>(i)] : nullptr;
        const bool ox = vx.weight > 0, oy = vy && vy->weight > 0;
        if (ox != oy) {
          if (first || !ox) ++c.observed_one;  // count each mismatch once
          continue;
        }
        if (!first || !ox) continue;
        ++c.observed_both;
        const double d = std::abs(static_cast<double>(vx.sdf) - vy->sdf);
        const double w = std::abs(static_cast<double>(vx.weight) - vy->weight) / std::max(vx.weight, vy->weight);
        c.sdf_diffs.push_back(d);
        c.max_sdf_diff = std::max(c.max_sdf_diff, d);
        c.max_weight_ratio_diff = std::max(c.max_weight_ratio_diff, w);
        c.sdf_off += d > sdf_tol;
        c.weight_off += w > weight_tol;
        c.label_off += vx.label != vy->label;
        c.histogram_off += vx.hist_label != vy->hist_label || vx.hist_count != vy->hist_count;
      }
    }
  };
  visit(a, b, true);
  visit(b, a, false);
  return c;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(ReferenceIntegration, SimpleGivesTheReferencesVoxelsUpToTheOrderOfTheSums) {
  // The same equations fused in another order (the optimised walk goes hit block by hit
  // block, colour by colour): the same voxels, distances and weights equal up to float
  // rounding, the same label histograms. With one truncation for every ray, with and
  // without semantics.
  for (const char* semantics : {"true", "false"}) {
    SCOPED_TRACE(std::string("semantics ") + semantics);
    const std::string common = std::string("{instances: false, dynamic_truncation: false, semantics: ") + semantics;
    const Comparison c = compare(integrateHall(common + ", strategy: simple}"), integrateHall(common + ", strategy: reference}"), 1e-5, 1e-5);
    std::printf("semantics %s: %zu voxels in both, %zu in one, max |dsdf| %.2e, max weight ratio %.2e, labels off %zu\n", semantics,
                c.observed_both, c.observed_one, c.max_sdf_diff, c.max_weight_ratio_diff, c.label_off);
    EXPECT_GT(c.observed_both, 100000u);
    EXPECT_EQ(c.observed_one, 0u);
    EXPECT_EQ(c.sdf_off, 0u) << c.max_sdf_diff;
    EXPECT_EQ(c.weight_off, 0u) << c.max_weight_ratio_diff;
    EXPECT_EQ(c.label_off, 0u);
    EXPECT_EQ(c.histogram_off, 0u);
  }
}

TEST(ReferenceIntegration, WithClassTruncationsOnlyTheClipDependsOnTheOrder) {
  // Rays of a thin class cast half-length bands. Where they and full-length bands fuse
  // into one voxel, eq. 4e clips the running distance to each ray's own truncation in
  // turn, and a clip does not commute with the sums: such voxels may end a few
  // millimetres apart. Weights, labels and every other voxel stay equal.
  const Comparison c = compare(integrateHall("{instances: false, strategy: simple}"), integrateHall("{instances: false, strategy: reference}"),
                               1e-5, 1e-5);
  std::printf("%zu voxels in both, %zu differ in distance (max %.4f m)\n", c.observed_both, c.sdf_off, c.max_sdf_diff);
  EXPECT_EQ(c.observed_one, 0u);
  EXPECT_EQ(c.weight_off, 0u);
  EXPECT_EQ(c.label_off, 0u);
  EXPECT_EQ(c.histogram_off, 0u);
  EXPECT_LT(static_cast<double>(c.sdf_off), 5e-4 * static_cast<double>(c.observed_both));
  EXPECT_LT(c.max_sdf_diff, 0.03);  // within the difference of the two truncations
}

TEST(ReferenceIntegration, MergedAndFastStayCloseToTheReference) {
  // merged and fast cast fewer bands (one per voxel of points, or at most a few): the
  // surface they give is the reference's to within a small part of a voxel where both
  // observed, and the labels are the same almost everywhere.
  const SemanticMap ref = integrateHall("{instances: false, strategy: reference}");
  for (const char* strategy : {"merged", "fast"}) {
    SCOPED_TRACE(strategy);
    const SemanticMap opt = integrateHall(std::string("{instances: false, strategy: ") + strategy + "}");
    const Comparison c = compare(opt, ref, 0.05, 1.0);
    const double med = median(c.sdf_diffs);
    const double labels_off = static_cast<double>(c.label_off) / static_cast<double>(c.observed_both);
    const double one_only = static_cast<double>(c.observed_one) / static_cast<double>(c.observed_both + c.observed_one);
    std::printf("%s: %zu voxels in both, %.2f %% in one only, median |dsdf| %.4f m, %.2f %% over 5 cm, labels off %.3f %%\n", strategy,
                c.observed_both, 100 * one_only, med, 100.0 * static_cast<double>(c.sdf_off) / static_cast<double>(c.observed_both),
                100 * labels_off);
    EXPECT_LT(med, 0.01);  // a tenth of a voxel
    EXPECT_LT(static_cast<double>(c.sdf_off) / static_cast<double>(c.observed_both), 0.05);
    EXPECT_LT(labels_off, 0.01);
    EXPECT_LT(one_only, 0.15);
  }
}

TEST(ReferenceIntegration, RunsAsAStrategyAndReportsItsWork) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{strategy: reference}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  LabelledCloud pts = hallScans().front().points;
  LabelledPoint bad;
  bad.x = bad.y = bad.z = NAN;
  pts.push_back(bad);
  tsdf->integrate(pts, hallScans().front().T_W_L, map, changed);
  EXPECT_GT(map.blockCount(), 100u);
  EXPECT_EQ(changed.size(), map.blockCount());
  EXPECT_GT(report.counter("integrator.voxel_updates"), static_cast<std::int64_t>(hallScans().front().points.size()));
  EXPECT_GE(report.counter("integrator.points_out_of_range"), 1);
}
