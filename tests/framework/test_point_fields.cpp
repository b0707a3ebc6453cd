// Decoding packed point layouts: every per-point time convention, byte order, bad points
// and inconsistent layouts.
#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include "semesh/errors.hpp"
#include "semesh/util/point_fields.hpp"

using namespace semesh;

namespace {

/// Builds a cloud of `n` points with the given fields; `fill(i, field, bytes)` writes values.
struct Packed {
  PointCloud2View view;
  std::vector<std::uint8_t> data;
  Packed(std::vector<FieldDesc> fields, std::uint32_t step, std::uint32_t n) {
    view.topic = "/test/points";
    view.stamp = 1000 * kNsPerSecond;
    view.fields = std::move(fields);
    view.point_step = step;
    view.width = n;
    view.height = 1;
    view.row_step = step * n;
    data.assign(static_cast<std::size_t>(step) * n, 0);
    view.data = data.data();
    view.size = data.size();
  }
  template <typename T>
  void set(std::uint32_t i, std::uint32_t offset, T v) {
    std::memcpy(data.data() + i * view.point_step + offset, &v, sizeof(T));
  }
};

std::vector<FieldDesc> xyz() { return {{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}, {"z", 8, FLOAT32, 1}}; }

}  // namespace

TEST(PointFields, OusterRelativeNanoseconds) {
  auto f = xyz();
  f.push_back({"t", 12, UINT32, 1});
  f.push_back({"ring", 16, UINT8, 1});
  Packed c(f, 20, 3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    c.set<float>(i, 0, 1.0f + i);
    c.set<std::uint32_t>(i, 12, 1000000u * i);
    c.set<std::uint8_t>(i, 16, static_cast<std::uint8_t>(7 + i));
  }
  DecodeStats st;
  const LidarScan s = decodePointCloud2(c.view, DecodeOptions{}, st);
  ASSERT_EQ(s.cloud->size(), 3u);
  EXPECT_EQ(s.stamp, 1000 * kNsPerSecond);
  EXPECT_EQ((*s.cloud)[2].t_ns, 2000000);
  EXPECT_EQ((*s.cloud)[1].ring, 8);
  EXPECT_FLOAT_EQ((*s.cloud)[2].x, 3.0f);
  EXPECT_EQ(st.time_source, "t (ns since stamp)");
}

TEST(PointFields, VelodyneRelativeSecondsAndHesaiAbsoluteSeconds) {
  auto f = xyz();
  f.push_back({"time", 12, FLOAT32, 1});
  Packed v(f, 16, 2);
  v.set<float>(0, 0, 1.0f);
  v.set<float>(1, 0, 1.0f);
  v.set<float>(1, 12, 0.05f);
  DecodeStats st;
  EXPECT_NEAR((*decodePointCloud2(v.view, DecodeOptions{}, st).cloud)[1].t_ns, 50000000, 2);

  auto h = xyz();
  h.push_back({"timestamp", 16, FLOAT64, 1});
  Packed a(h, 24, 2);
  a.set<float>(0, 0, 2.0f);
  a.set<float>(1, 0, 2.0f);
  a.set<double>(0, 16, 1635236489.468);
  a.set<double>(1, 16, 1635236489.518);
  const LidarScan s = decodePointCloud2(a.view, DecodeOptions{}, st);
  EXPECT_NEAR(static_cast<double>(s.stamp), 1635236489.468e9, 1e3);  // the earliest point
  EXPECT_EQ((*s.cloud)[0].t_ns, 0);
  EXPECT_NEAR((*s.cloud)[1].t_ns, 50000000, 1000);
}

TEST(PointFields, LuminarSecondsPlusNanosecondsAndLaserId) {
  auto f = xyz();
  f.push_back({"time_sec", 12, UINT32, 1});
  f.push_back({"time_nsec", 16, UINT32, 1});
  f.push_back({"laser_id", 20, UINT16, 1});
  Packed c(f, 24, 2);
  c.set<float>(0, 0, 5.0f);
  c.set<float>(1, 0, 5.0f);
  c.set<std::uint32_t>(0, 12, 100u);
  c.set<std::uint32_t>(0, 16, 900000000u);
  c.set<std::uint32_t>(1, 12, 101u);
  c.set<std::uint32_t>(1, 16, 10000000u);
  c.set<std::uint16_t>(1, 20, 3);
  DecodeStats st;
  const LidarScan s = decodePointCloud2(c.view, DecodeOptions{}, st);
  EXPECT_EQ(s.stamp, 100 * kNsPerSecond + 900000000);
  EXPECT_NEAR((*s.cloud)[1].t_ns, 110000000, 100);
  EXPECT_EQ((*s.cloud)[1].ring, 3);
}

TEST(PointFields, NoTimeFieldUsesAzimuthOrNone) {
  Packed c(xyz(), 12, 2);
  c.set<float>(0, 0, -1.0f);  // behind the sensor: azimuth 0, the sweep's start
  c.set<float>(1, 0, 1.0f);   // in front: half a revolution later
  DecodeStats st;
  const LidarScan s = decodePointCloud2(c.view, DecodeOptions{}, st);
  EXPECT_EQ((*s.cloud)[0].t_ns, 0);
  EXPECT_NEAR((*s.cloud)[1].t_ns, 50000000, 10);
  DecodeOptions none;
  none.fallback = PointTime::None;
  EXPECT_EQ((*decodePointCloud2(c.view, none, st).cloud)[1].t_ns, 0);
}

TEST(PointFields, DropsAndCountsBadPoints) {
  Packed c(xyz(), 12, 4);
  c.set<float>(0, 0, std::numeric_limits<float>::quiet_NaN());
  c.set<float>(2, 0, 500.0f);
  c.set<float>(3, 0, 3.0f);
  DecodeOptions o;
  o.max_range = 100;
  DecodeStats st;
  const LidarScan s = decodePointCloud2(c.view, o, st);
  EXPECT_EQ(s.cloud->size(), 1u);
  EXPECT_EQ(st.dropped_nonfinite, 1u);
  EXPECT_EQ(st.dropped_zero_range, 1u);
  EXPECT_EQ(st.dropped_out_of_range, 1u);
  EXPECT_EQ(st.points_in, 4u);
}

TEST(PointFields, BigEndianCloudsAreSwapped) {
  Packed c(xyz(), 12, 1);
  c.view.is_bigendian = true;
  const float v = 2.5f;
  std::uint8_t b[4];
  std::memcpy(b, &v, 4);
  for (int k = 0; k < 4; ++k) c.data[static_cast<std::size_t>(k)] = b[3 - k];
  DecodeStats st;
  EXPECT_FLOAT_EQ((*decodePointCloud2(c.view, DecodeOptions{}, st).cloud)[0].x, 2.5f);
}

TEST(PointFields, ErrorsNameTopicFieldAndWhatExists) {
  Packed c(xyz(), 12, 2);
  DecodeOptions o;
  o.time_field = "stamp";
  DecodeStats st;
  try {
    decodePointCloud2(c.view, o, st);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("/test/points: error: time field 'stamp' is not in the cloud; fields: x, y, z"), std::string::npos) << e.what();
  }
  Packed short_data(xyz(), 12, 4);
  short_data.view.size = 30;
  EXPECT_THROW(decodePointCloud2(short_data.view, DecodeOptions{}, st), DataError);
  Packed no_z({{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}}, 8, 1);
  EXPECT_THROW(decodePointCloud2(no_z.view, DecodeOptions{}, st), DataError);
  Packed outside({{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}, {"z", 10, FLOAT32, 1}}, 12, 1);
  EXPECT_THROW(decodePointCloud2(outside.view, DecodeOptions{}, st), DataError);
}

// The common layouts are read with plain loads, any other through a conversion per field:
// the same cloud in this machine's byte order and byte-swapped (big-endian) decodes to the
// same points, odd values (NaN and infinite intensities, far rings) included.
TEST(PointFields, CommonLayoutsDecodeAsTheGeneralPath) {
  for (std::uint8_t ring_type : {UINT8, UINT16}) {
    const std::uint32_t ring_size = ring_type == UINT8 ? 1 : 2;
    std::vector<FieldDesc> f = xyz();
    f.push_back({"intensity", 12, FLOAT32, 1});
    f.push_back({"t", 16, UINT32, 1});
    f.push_back({"ring", 20, ring_type, 1});
    const std::uint32_t n = 500;
    Packed little(f, 24, n), big(f, 24, n);
    big.view.is_bigendian = true;
    auto swapped = [](auto v) {
      std::uint8_t b[sizeof v];
      std::memcpy(b, &v, sizeof v);
      std::reverse(b, b + sizeof v);
      decltype(v) out;
      std::memcpy(&out, b, sizeof v);
      return out;
    };
    for (std::uint32_t i = 0; i < n; ++i) {
      const float x = 0.5f + 0.37f * static_cast<float>(i % 41), y = -3.0f + 0.011f * static_cast<float>(i), z = 0.25f * static_cast<float>(i % 7);
      const float intensity = i % 50 == 0 ? NAN : (i % 50 == 1 ? INFINITY : (i % 50 == 2 ? -INFINITY : 0.1f * static_cast<float>(i)));
      const std::uint32_t t = 99000u * i;
      const std::uint16_t ring = static_cast<std::uint16_t>(ring_type == UINT8 ? i % 256 : i * 131);
      for (auto [packed, swap] : {std::pair<Packed*, bool>{&little, false}, {&big, true}}) {
        packed->set<float>(i, 0, swap ? swapped(x) : x);
        packed->set<float>(i, 4, swap ? swapped(y) : y);
        packed->set<float>(i, 8, swap ? swapped(z) : z);
        packed->set<float>(i, 12, swap ? swapped(intensity) : intensity);
        packed->set<std::uint32_t>(i, 16, swap ? swapped(t) : t);
        if (ring_size == 1) {
          packed->set<std::uint8_t>(i, 20, static_cast<std::uint8_t>(ring));
          packed->set<std::uint8_t>(i, 21, 0xAB);  // the next field's byte: a ring read too wide would show it
        } else {
          packed->set<std::uint16_t>(i, 20, swap ? swapped(ring) : ring);
        }
      }
    }
    DecodeStats st_little, st_big;
    const LidarScan a = decodePointCloud2(little.view, DecodeOptions{}, st_little);
    const LidarScan b = decodePointCloud2(big.view, DecodeOptions{}, st_big);
    ASSERT_EQ(a.cloud->size(), n);
    ASSERT_EQ(b.cloud->size(), n);
    for (std::uint32_t i = 0; i < n; ++i) {
      const LidarPoint &p = (*a.cloud)[i], &q = (*b.cloud)[i];
      EXPECT_EQ(std::memcmp(&p.x, &q.x, 3 * sizeof(float)), 0) << i;
      EXPECT_EQ(std::memcmp(&p.intensity, &q.intensity, sizeof(float)), 0) << i << ": " << p.intensity << " / " << q.intensity;
      EXPECT_EQ(p.t_ns, q.t_ns) << i;
      EXPECT_EQ(p.ring, q.ring) << i;
    }
    EXPECT_EQ((*a.cloud)[0].intensity, 0.0f);  // NaN intensity: 0
    EXPECT_EQ((*a.cloud)[1].intensity, std::numeric_limits<float>::max());
    EXPECT_EQ((*a.cloud)[7].t_ns, 7 * 99000);
  }
}
