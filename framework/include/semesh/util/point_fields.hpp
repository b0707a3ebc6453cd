#pragma once
// Decoding packed point layouts (sensor_msgs/PointCloud2, pcl::PCLPointCloud2 from PCD/PLY,
// KITTI .bin) into LiDAR scans. No ROS types: the same code serves the rosbag and folder
// sources, and tests and fuzzers feed it raw bytes.
//
// Per-point time conventions understood (field name, type -> meaning):
//   t           uint32   ns since the scan stamp            (Ouster)
//   offset_time uint32   ns since the scan stamp            (Livox)
//   time        float32  s since the scan stamp             (Velodyne)
//   timestamp   float64  absolute s                          (Hesai)
//   time_sec + time_nsec uint32 pair, absolute              (Luminar)
// A cloud without any of them gets times from the azimuth (spinning sensor) or none.
#include <cstdint>
#include <string>
#include <vector>

#include "semesh/messages.hpp"
#include "semesh/params.hpp"
#include "semesh/report.hpp"

namespace semesh {

/// sensor_msgs/PointField datatypes.
enum FieldType : std::uint8_t { INT8 = 1, UINT8 = 2, INT16 = 3, UINT16 = 4, INT32 = 5, UINT32 = 6, FLOAT32 = 7, FLOAT64 = 8 };

struct FieldDesc {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 1;
};

struct PointCloud2View {
  std::string topic;
  Timestamp stamp = 0;  ///< header stamp
  std::uint32_t height = 0, width = 0, point_step = 0, row_step = 0;
  bool is_bigendian = false;
  std::vector<FieldDesc> fields;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

enum class PointTime { Auto, Azimuth, None };

struct DecodeOptions {
  std::string time_field = "auto";  ///< "auto", a field name, or "time_sec+time_nsec"
  std::string ring_field = "auto";  ///< "auto" (ring, laser_id, line) or a field name
  PointTime fallback = PointTime::Azimuth;  ///< when the cloud has no time field
  double scan_period_s = 0.1;       ///< for azimuth-derived times
  double min_range = 0.0;           ///< closer returns are dropped (0-range always is)
  double max_range = 1e9;
};

struct DecodeStats {
  std::size_t points_in = 0;
  std::size_t dropped_nonfinite = 0;
  std::size_t dropped_zero_range = 0;
  std::size_t dropped_out_of_range = 0;
  std::string time_source;  ///< which convention was used
};

/// Throws DataError (naming the topic, the field and the fields that exist) for a cloud
/// whose layout is inconsistent or whose requested fields are missing.
LidarScan decodePointCloud2(const PointCloud2View& cloud, const DecodeOptions& options, DecodeStats& stats);

std::size_t fieldTypeSize(std::uint8_t datatype);

/// The parameters every source that decodes point layouts takes (time_field, point_time,
/// ring_field, scan_period, min_range, max_range), and reading them back.
std::vector<ParamSpec> pointDecodingParams();
DecodeOptions decodeOptionsFrom(const ParamSet& params);
/// Adds a source's decoding counters to the run report (source.points_*).
void reportDecodeStats(RunReport& report, const DecodeStats& stats);

}  // namespace semesh
