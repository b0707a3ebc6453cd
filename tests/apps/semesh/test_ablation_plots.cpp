// The ablation's per-variant chart: dots on an axis fitted to the values, so that F1 of
// 92.60 and 92.65 read as close (their positions), not as a bar twice the other's length.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "ablation_plots.hpp"
#include "test_support.hpp"

using namespace semesh::cli;

namespace {

/// Rows of column x whose pixel is strongly coloured (a dot, not the white, black or grey
/// of the frame, grid and text).
std::vector<int> colouredRows(const cv::Mat& img, int x) {
  std::vector<int> rows;
  for (int y = 0; y < img.rows; ++y) {
    const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
    const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
    if (mx - mn > 60) rows.push_back(y);
  }
  return rows;
}

}  // namespace

TEST(AblationPlots, TheValueAxisFitsTheValues) {
  const ValueAxis a = valueAxis({92.60, 92.65});
  EXPECT_LT(a.lo, 92.60);
  EXPECT_GT(a.hi, 92.65);
  EXPECT_LT(a.hi - a.lo, 1.5);  // zoomed in: about 1 % of the values
  EXPECT_GT(a.lo, 90.0);
  // Differences far below 1 % of the values get no magnifying glass.
  const ValueAxis noise = valueAxis({86.0029, 86.0032});
  EXPECT_GT(noise.hi - noise.lo, 0.8);
  const ValueAxis same = valueAxis({50.0, 50.0});  // no spread: still a range
  EXPECT_LT(same.lo, 50.0);
  EXPECT_GT(same.hi, 50.0);
  const ValueAxis none = valueAxis({});
  EXPECT_LT(none.lo, none.hi);
}

TEST(AblationPlots, DotsSitAtTheirValues) {
  semesh::test::TempDir d;
  const ValueAxis a = plotDots(d.file("dots.png"), "F1", "F1 [%]", {"low", "high"}, {92.2, 92.9});
  const cv::Mat img = cv::imread(d.file("dots.png"));
  ASSERT_FALSE(img.empty());
  // Two variants over the plot's 600 px: dots at x = 80 + 150 and 80 + 450.
  const std::vector<int> low = colouredRows(img, 230), high = colouredRows(img, 530);
  ASSERT_FALSE(low.empty());
  ASSERT_FALSE(high.empty());
  const double centre_low = (low.front() + low.back()) / 2.0, centre_high = (high.front() + high.back()) / 2.0;
  // 560 px tall, 50 above and 70 below the plot: 440 px for the axis.
  auto rowOf = [&](double v) { return 560 - 70 - 440 * (v - a.lo) / (a.hi - a.lo); };
  EXPECT_NEAR(centre_low, rowOf(92.2), 2.0);
  EXPECT_NEAR(centre_high, rowOf(92.9), 2.0);
}
