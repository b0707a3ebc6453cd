// The odometry's local map: its 27-cell nearest search against a brute-force search over
// the map's own points, and the candidate cache of the registration iterations against
// fitting each plane afresh.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "semesh/util/local_map.hpp"

using namespace semesh;

namespace {

constexpr double kResolution = 0.3;

/// A room corner, three walls and a floor, plus clutter: points near planes, as lio's map holds.
LocalMap roomMap(std::mt19937& rng) {
  LocalMap map(kResolution);
  std::uniform_real_distribution<double> u(0.0, 6.0), noise(-0.01, 0.01);
  for (int i = 0; i < 20000; ++i) {
    const double a = u(rng), b = u(rng) * 0.5;
    switch (i % 4) {
      case 0: map.insert({a, b, noise(rng)}); break;           // floor
      case 1: map.insert({a, noise(rng), b}); break;           // wall y = 0
      case 2: map.insert({noise(rng), a, b}); break;           // wall x = 0
      default: map.insert({a, u(rng), u(rng) * 0.5}); break;   // clutter
    }
  }
  return map;
}

std::int64_t cell(double v) { return static_cast<std::int64_t>(std::floor(v / kResolution)); }

}  // namespace

TEST(LocalMap, NearestIsTheBruteForceNearestOfTheSurroundingCells) {
  std::mt19937 rng(5);
  const LocalMap map = roomMap(rng);
  std::vector<Eigen::Vector3d> all;
  map.forEachPoint([&](const Eigen::Vector3f& p) { all.push_back(p.cast<double>()); });
  std::uniform_real_distribution<double> u(-0.5, 6.5);
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3d q(u(rng), u(rng), u(rng) * 0.5);
    std::vector<double> expected;
    for (const auto& p : all)
      if (std::abs(cell(p.x()) - cell(q.x())) <= 1 && std::abs(cell(p.y()) - cell(q.y())) <= 1 &&
          std::abs(cell(p.z()) - cell(q.z())) <= 1)
        expected.push_back((p - q).squaredNorm());
    std::sort(expected.begin(), expected.end());
    Eigen::Vector3d out[5];
    double sq[5];
    const int n = map.nearest(q, 5, out, sq);
    ASSERT_EQ(n, static_cast<int>(std::min<std::size_t>(5, expected.size())));
    for (int i = 0; i < n; ++i) {
      EXPECT_DOUBLE_EQ(sq[i], expected[static_cast<std::size_t>(i)]);
      EXPECT_DOUBLE_EQ((out[i] - q).squaredNorm(), sq[i]);
    }
  }
}

TEST(LocalMap, CandidateCacheFitsThePlanesOfAFreshSearch) {
  std::mt19937 rng(9);
  const LocalMap map = roomMap(rng);
  std::uniform_real_distribution<double> u(0.0, 6.0), step(-0.2, 0.2);
  std::vector<Eigen::Vector3d> queries;
  for (int i = 0; i < 2000; ++i) queries.emplace_back(u(rng), i % 2 ? 0.02 : u(rng), i % 2 ? u(rng) * 0.5 : 0.01);
  CandidateCache cache;
  cache.reset(queries.size());
  int same_cell = 0, moved_cell = 0, planes = 0;
  // Three rounds as three iterations of a registration: the queries drift by up to 0.2 m,
  // some across a cell face.
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (round > 0) {
        const std::uint64_t before = map.cellKey(queries[i]);
        queries[i] += Eigen::Vector3d(step(rng), step(rng), step(rng)) * (round == 1 ? 0.1 : 1.0);
        (map.cellKey(queries[i]) == before ? same_cell : moved_cell)++;
      }
      LocalPlane cached, fresh;
      const bool a = cache.fitPlane(map, i, queries[i], 1.0, 0.1, cached);
      const bool b = map.fitPlane(queries[i], 1.0, 0.1, fresh);
      ASSERT_EQ(a, b) << "query " << i << ", round " << round;
      if (!a) continue;
      ++planes;
      EXPECT_EQ(cached.n, fresh.n);
      EXPECT_EQ(cached.d, fresh.d);
    }
  }
  EXPECT_GT(planes, 3000);
  EXPECT_GT(same_cell, 1000);  // both branches of the cache taken
  EXPECT_GT(moved_cell, 200);
}

TEST(LocalMap, InsertingAScanAtOnceGivesTheMapOfInsertingPointByPoint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  std::vector<Eigen::Vector3d> scan;
  for (int i = 0; i < 5000; ++i) scan.emplace_back(u(rng), u(rng), u(rng) * 0.2);  // many points share cells
  for (std::size_t count : {std::size_t{0}, std::size_t{5}, scan.size()}) {
    LocalMap one_by_one(kResolution), at_once(kResolution);
    for (std::size_t i = 0; i < count; ++i) one_by_one.insert(scan[i]);
    at_once.insertEach(count, [&](std::size_t i) { return scan[i]; });
    std::vector<Eigen::Vector3f> a, b;
    one_by_one.forEachPoint([&](const Eigen::Vector3f& p) { a.push_back(p); });
    at_once.forEachPoint([&](const Eigen::Vector3f& p) { b.push_back(p); });
    EXPECT_EQ(a, b) << count << " points";
    if (count == scan.size()) {
      EXPECT_LT(a.size(), count);  // the first point of a cell stays
    }
  }
}
