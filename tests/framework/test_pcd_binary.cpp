// The labelled scans' PCD files are packed by semesh (packPcdBinary) rather than written
// by PCL: the bytes must be PCL's own, which is the independent reference here, and PCL's
// reader must give the points back.
#include <random>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include "semesh/point_types.hpp"
#include "semesh/util/pcd_binary.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::readFile;
using semesh::test::TempDir;

namespace {

LabelledCloud randomLabelledCloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::uniform_int_distribution<std::uint32_t> any;
  LabelledCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    LabelledPoint p;
    p.x = u(rng), p.y = u(rng), p.z = u(rng);
    p.intensity = u(rng);
    p.t_ns = static_cast<std::int32_t>(any(rng));
    p.ring = static_cast<std::uint16_t>(any(rng));
    p.label = static_cast<std::uint16_t>(any(rng));
    p.instance = any(rng);
    p.confidence = u(rng);
    p.index = any(rng);
    p.views = static_cast<std::uint8_t>(any(rng));
    c.push_back(p);
  }
  return c;
}

template <typename PointT>
std::string pclBytes(const pcl::PointCloud<PointT>& cloud, const std::string& path) {
  EXPECT_EQ(pcl::PCDWriter().writeBinary(path, cloud), 0);
  return readFile(path);
}

}  // namespace

TEST(PcdBinary, GivesPclsOwnBytesForLabelledScans) {
  TempDir dir;
  for (std::size_t n : {std::size_t{1}, std::size_t{7}, std::size_t{5000}}) {
    LabelledCloud cloud = randomLabelledCloud(n, static_cast<unsigned>(n));
    cloud.sensor_origin_ = Eigen::Vector4f(1.5f, -2.f, 0.25f, 0.f);
    cloud.sensor_orientation_ = Eigen::Quaternionf(Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitZ()));
    std::string packed;
    packPcdBinary(cloud, packed);
    EXPECT_EQ(packed, pclBytes(cloud, dir.file("pcl.pcd"))) << n << " points";

    LabelledCloud back;
    const std::string ours = dir.file("ours.pcd");
    {
      std::ofstream f(ours, std::ios::binary);
      f.write(packed.data(), static_cast<std::streamsize>(packed.size()));
    }
    ASSERT_EQ(pcl::io::loadPCDFile(ours, back), 0);
    ASSERT_EQ(back.size(), n);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(back[i].x, cloud[i].x);
      EXPECT_EQ(back[i].t_ns, cloud[i].t_ns);
      EXPECT_EQ(back[i].label, cloud[i].label);
      EXPECT_EQ(back[i].instance, cloud[i].instance);
      EXPECT_EQ(back[i].index, cloud[i].index);
      EXPECT_EQ(back[i].views, cloud[i].views);
    }
  }
}

TEST(PcdBinary, GivesPclsOwnBytesForOtherLayouts) {
  TempDir dir;
  // An organised cloud of another point type (height > 1), and an empty one.
  LidarCloud organised;
  organised.resize(6);
  for (std::size_t i = 0; i < 6; ++i) {
    organised[i].x = static_cast<float>(i);
    organised[i].t_ns = static_cast<std::int32_t>(1000 * i);
    organised[i].ring = static_cast<std::uint16_t>(i % 2);
  }
  organised.width = 3;  // after resize(), which makes the cloud one row
  organised.height = 2;
  std::string packed;
  packPcdBinary(organised, packed);
  EXPECT_EQ(packed, pclBytes(organised, dir.file("organised.pcd")));

  const LabelledCloud empty;
  packPcdBinary(empty, packed);
  EXPECT_EQ(packed, pclBytes(empty, dir.file("empty.pcd")));
}
