// The one spatial key and the flat table every cell index goes through: checked against
// std::unordered_map over random insertions, lookups and erasures.
#include <random>
#include <unordered_map>
#include <unordered_set>

#include <gtest/gtest.h>

#include "semesh/spatial_key.hpp"

using namespace semesh;

TEST(SpatialKey, IsOneToOneOverTheWholeRangeOfEachAxis) {
  const std::int64_t lo = -(std::int64_t{1} << 20), hi = (std::int64_t{1} << 20) - 1;
  std::unordered_set<std::uint64_t> keys;
  for (std::int64_t x : {lo, lo + 1, std::int64_t{-1}, std::int64_t{0}, std::int64_t{1}, hi - 1, hi})
    for (std::int64_t y : {lo, std::int64_t{-1}, std::int64_t{0}, hi})
      for (std::int64_t z : {lo, std::int64_t{-1}, std::int64_t{0}, hi}) {
        const std::uint64_t k = spatialKey(x, y, z);
        EXPECT_NE(k, FlatKeyTable<int>::kNoKey);
        EXPECT_LT(k, std::uint64_t{1} << 63);
        EXPECT_TRUE(keys.insert(k).second) << x << " " << y << " " << z;
      }
  // x lowest, 21 bits an axis, offset by 2^20: the layout the saved maps' order rests on.
  EXPECT_EQ(spatialKey(0, 0, 0), (std::uint64_t{1} << 20) | (std::uint64_t{1} << 41) | (std::uint64_t{1} << 62));
  EXPECT_EQ(spatialKey(Eigen::Vector3i(3, -2, 7)), spatialKey(3, -2, 7));
}

TEST(SpatialKey, CellOfAPointRoundsDown) {
  EXPECT_EQ(spatialKeyOf(Eigen::Vector3d(0.05, -0.05, 0.0), 10.0), spatialKey(0, -1, 0));
  EXPECT_EQ(spatialKeyOf(Eigen::Vector3f(1.0f, 2.5f, -2.5f), 1.0), spatialKey(1, 2, -3));
}

TEST(FlatKeyTable, AgreesWithUnorderedMapOverRandomOperations) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> coord(-40, 40), op(0, 9);
  FlatKeyTable<int> table(16, 75);  // small, so that it grows many times
  std::unordered_map<std::uint64_t, int> reference;
  for (int step = 0; step < 200000; ++step) {
    const std::uint64_t k = spatialKey(coord(rng), coord(rng), coord(rng) / 8);
    const int o = op(rng);
    if (o < 5) {
      bool added = false;
      int& v = table.findOrInsert(k, [&] { return step; }, &added);
      const auto [it, fresh] = reference.try_emplace(k, step);
      ASSERT_EQ(added, fresh);
      ASSERT_EQ(v, it->second);
    } else if (o < 8) {
      ASSERT_EQ(table.erase(k), reference.erase(k) == 1);
    } else {
      const int* v = table.find(k);
      const auto it = reference.find(k);
      ASSERT_EQ(v != nullptr, it != reference.end());
      if (v) {
        ASSERT_EQ(*v, it->second);
      }
    }
    ASSERT_EQ(table.size(), reference.size());
  }
  std::size_t seen = 0;
  table.forEach([&](std::uint64_t key, int value) {
    ++seen;
    ASSERT_EQ(reference.at(key), value);
  });
  EXPECT_EQ(seen, reference.size());
  EXPECT_LE(table.size() * 100, table.capacity() * 75);
}

TEST(FlatKeyTable, IterationOrderDependsOnlyOnTheKeysAndTheirOrder) {
  auto fill = [](FlatKeyTable<int>& t) {
    for (int i = 0; i < 5000; ++i) t.insertNew(spatialKey(i % 97, i / 97, -i % 13), i);
    for (int i = 0; i < 5000; i += 3) t.erase(spatialKey(i % 97, i / 97, -i % 13));
  };
  FlatKeyTable<int> a, b;
  fill(a);
  fill(b);
  std::vector<int> order_a, order_b;
  a.forEach([&](std::uint64_t, int v) { order_a.push_back(v); });
  b.forEach([&](std::uint64_t, int v) { order_b.push_back(v); });
  EXPECT_EQ(order_a, order_b);
  EXPECT_EQ(order_a.size(), 5000u - 1667u);
}

TEST(FlatKeyTable, HoldsMoveOnlyValues) {
  FlatKeyTable<std::unique_ptr<int>> t;
  t.insertNew(1, std::make_unique<int>(5));
  t.findOrInsert(2, [] { return std::make_unique<int>(6); });
  ASSERT_NE(t.find(1), nullptr);
  EXPECT_EQ(**t.find(1), 5);
  EXPECT_TRUE(t.erase(1));
  EXPECT_EQ(t.find(1), nullptr);
  EXPECT_EQ(**t.find(2), 6);
  t.clear();
  EXPECT_TRUE(t.empty());
  EXPECT_EQ(t.find(2), nullptr);
}
