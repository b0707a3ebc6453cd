// The map file: exact round trips, the same bytes for the same map, and every kind of
// damage detected and named.
#include <random>

#include <gtest/gtest.h>

#include "semesh/errors.hpp"
#include "semesh/host/map_io.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::readFile;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

SemanticMap randomMap(std::size_t blocks, unsigned seed) {
  SemanticMap map(0.07);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> coord(-50, 50);
  std::uniform_real_distribution<float> real(-1, 1);
  std::uniform_int_distribution<int> u16(0, 65535);
  while (map.blockCount() < blocks) {
    SemanticMap::Block& b = map.allocate(BlockIndex(coord(rng), coord(rng), coord(rng)));
    for (SemanticVoxel& v : b.voxels) {
      v.sdf = real(rng);
      v.weight = std::abs(real(rng)) * 100;
      v.label = static_cast<std::uint16_t>(u16(rng));
      v.instance = static_cast<std::uint16_t>(u16(rng));
      for (auto& l : v.hist_label) l = static_cast<std::uint16_t>(u16(rng));
      for (auto& c : v.hist_count) c = static_cast<std::uint16_t>(u16(rng));
      v.s_sem = static_cast<std::uint16_t>(u16(rng));
      v.s_geom = static_cast<std::uint16_t>(u16(rng));
    }
  }
  return map;
}

bool sameVoxel(const SemanticVoxel& a, const SemanticVoxel& b) {
  return a.sdf == b.sdf && a.weight == b.weight && a.label == b.label && a.instance == b.instance && a.hist_label == b.hist_label &&
         a.hist_count == b.hist_count && a.s_sem == b.s_sem && a.s_geom == b.s_geom;
}

std::string errorOf(const std::string& bytes) {
  try {
    parseMap(bytes, "damaged.smap");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MapFile, RoundTripsExactlyAndWritesTheSameBytesForTheSameMap) {
  TempDir d;
  const SemanticMap map = randomMap(40, 1);
  MapFileInfo info;
  info.scans = 1234;
  info.classes = "/some/classes.yaml";
  info.written_by = "semesh test";
  saveMap(map, info, d.file("a.smap"));
  MapFileInfo back_info;
  const SemanticMap back = loadMap(d.file("a.smap"), &back_info);
  EXPECT_EQ(back_info.scans, 1234u);
  EXPECT_EQ(back_info.classes, "/some/classes.yaml");
  EXPECT_EQ(back_info.blocks, 40u);
  EXPECT_DOUBLE_EQ(back.voxelSize(), 0.07);
  ASSERT_EQ(back.blockCount(), map.blockCount());
  std::size_t different = 0;
  for (const BlockIndex& b : map.blockIndices()) {
    const auto* x = map.find(b);
    const auto* y = back.find(b);
    ASSERT_NE(y, nullptr);
    for (std::size_t i = 0; i < x->voxels.size(); ++i) different += !sameVoxel(x->voxels[i], y->voxels[i]);
  }
  EXPECT_EQ(different, 0u);
  saveMap(back, info, d.file("b.smap"));
  EXPECT_EQ(readFile(d.file("a.smap")), readFile(d.file("b.smap"))) << "a map read and written again changes no byte";
  for (boost::filesystem::directory_iterator it(d.file("")), end; it != end; ++it)  // no temporary left behind
    EXPECT_EQ(it->path().filename().string().find(".partial"), std::string::npos) << it->path();
  saveMap(SemanticMap(0.1), info, d.file("empty.smap"));
  EXPECT_EQ(loadMap(d.file("empty.smap")).blockCount(), 0u);
}

TEST(MapFile, TruncationAndCorruptionAreDetectedAndNamed) {
  TempDir d;
  saveMap(randomMap(5, 2), MapFileInfo{}, d.file("m.smap"));
  const std::string good = readFile(d.file("m.smap"));
  ASSERT_EQ(errorOf(good), "");
  // Cut anywhere: never accepted.
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{30}, good.size() / 3, good.size() / 2, good.size() - 21, good.size() - 1}) {
    const std::string e = errorOf(good.substr(0, cut));
    EXPECT_NE(e, "") << "cut at " << cut;
    EXPECT_NE(e.find("damaged.smap"), std::string::npos) << e;
  }
  EXPECT_NE(errorOf(good.substr(0, good.size() / 2)).find("truncated"), std::string::npos);
  EXPECT_NE(errorOf(good.substr(0, 4)).find("not a semesh map"), std::string::npos);
  // One flipped bit anywhere after the magic: detected.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bad = good;
    const std::size_t at = 8 + rng() % (bad.size() - 8);
    bad[at] = static_cast<char>(bad[at] ^ (1 << (rng() % 8)));
    EXPECT_NE(errorOf(bad), "") << "flip at byte " << at;
  }
  std::string block_flip = good;
  block_flip[good.size() / 2] ^= 0x10;
  EXPECT_NE(errorOf(block_flip).find("fails its checksum"), std::string::npos) << errorOf(block_flip);
  EXPECT_NE(errorOf(good + "x").find("after its trailer"), std::string::npos);
  std::string version = good;
  version[8] = 9;  // the version field (the header's checksum would fail too; the version is named first)
  EXPECT_NE(errorOf(version).find("version 9"), std::string::npos) << errorOf(version);
  EXPECT_THROW(loadMap(d.file("missing.smap")), DataError);
  EXPECT_THROW(saveMap(randomMap(1, 4), MapFileInfo{}, "/proc/semesh-no/m.smap"), DataError);
}

TEST(MapFile, TheFinerLevelRoundTripsAndAMapWithoutOneStaysVersionOne) {
  TempDir d;
  SemanticMap map = randomMap(12, 5);
  SemanticMap& fine = map.enableFine();
  const SemanticMap extra = randomMap(9, 6);
  for (const BlockIndex& b : extra.blockIndices()) fine.allocate(b).voxels = extra.find(b)->voxels;
  saveMap(map, MapFileInfo{}, d.file("two.smap"));
  MapFileInfo info;
  const SemanticMap back = loadMap(d.file("two.smap"), &info);
  EXPECT_EQ(info.blocks, 12u);
  EXPECT_EQ(info.fine_blocks, 9u);
  ASSERT_NE(back.fine(), nullptr);
  EXPECT_DOUBLE_EQ(back.fine()->voxelSize(), map.fine()->voxelSize());
  EXPECT_DOUBLE_EQ(back.fine()->gridOffset(), map.fine()->gridOffset());
  ASSERT_EQ(back.fine()->blockCount(), 9u);
  std::size_t different = 0;
  for (const BlockIndex& b : fine.blockIndices())
    for (std::size_t i = 0; i < fine.find(b)->voxels.size(); ++i) different += !sameVoxel(fine.find(b)->voxels[i], back.fine()->find(b)->voxels[i]);
  EXPECT_EQ(different, 0u);
  const std::string bytes = readFile(d.file("two.smap"));
  EXPECT_EQ(bytes[8], 2) << "format 2 with a finer level";
  // Damage in a fine block is found and named as such.
  std::string bad = bytes;
  bad[bytes.size() - 30 - 16384 / 2] ^= 0x04;
  EXPECT_NE(errorOf(bad).find("fine-level block"), std::string::npos) << errorOf(bad);
  EXPECT_NE(errorOf(bytes.substr(0, bytes.size() - 20000)).find("truncated"), std::string::npos);
  // Without a finer level: version 1, as before.
  saveMap(randomMap(3, 7), MapFileInfo{}, d.file("one.smap"));
  EXPECT_EQ(readFile(d.file("one.smap"))[8], 1);
  EXPECT_EQ(loadMap(d.file("one.smap")).fine(), nullptr);
}
