#include <gtest/gtest.h>

#include "semesh/util/text_match.hpp"

using namespace semesh;

TEST(TextMatch, EditDistanceCountsEdits) {
  EXPECT_EQ(editDistance("voxel_size", "voxel_size"), 0u);
  EXPECT_EQ(editDistance("voxel_sise", "voxel_size"), 1u);
  EXPECT_EQ(editDistance("", "abc"), 3u);
  EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
}

TEST(TextMatch, SuggestsOnlyPlausibleNames) {
  const std::vector<std::string> keys{"voxel_size", "truncation", "weighting", "max_range"};
  EXPECT_EQ(didYouMean("voxle_size", keys), " (did you mean 'voxel_size'?)");
  EXPECT_EQ(didYouMean("completely_different", keys), "");
  const auto m = closestMatches("rosbg", {"rosbag", "folder", "rosbag2"});
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.front(), "rosbag");
}
