#pragma once
// PCL-registered point types shared by every stage.
//
// PCL_NO_PRECOMPILE makes PCL's templated algorithms (filters, kd-trees, IO) instantiate
// for these custom types instead of only for PCL's precompiled built-in types.
#ifndef PCL_NO_PRECOMPILE
#define PCL_NO_PRECOMPILE
#endif
#include <cstdint>
#include <limits>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>

#include "semesh/export.hpp"

namespace semesh {

/// Class id meaning "no semantic label" (geometry-only observation).
constexpr std::uint16_t kNoLabel = std::numeric_limits<std::uint16_t>::max();

/// A raw LiDAR return in the sensor frame L.
struct EIGEN_ALIGN16 LidarPoint {
  PCL_ADD_POINT4D;
  float intensity;
  std::int32_t t_ns;   ///< time of this return relative to the scan stamp, nanoseconds
  std::uint16_t ring;  ///< laser / beam index
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

/// A LiDAR return after label transfer.
struct EIGEN_ALIGN16 LabelledPoint {
  PCL_ADD_POINT4D;
  float intensity;
  std::int32_t t_ns;
  std::uint16_t ring;
  std::uint16_t label;     ///< semantic class id, kNoLabel when geometry-only
  /// Mask segment, 0 when none: unique within the scan, bits 16-31 the camera frame it
  /// came from (one frame's segments are distinct objects; two frames' may be one).
  std::uint32_t instance;
  float confidence;        ///< score of the mask that gave the label, 0 when none
  std::uint32_t index;     ///< index of this point in the input scan
  std::uint8_t views;      ///< how many cameras' images the point projects into
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

/// A vertex of the output mesh.
struct EIGEN_ALIGN16 MeshVertex {
  PCL_ADD_POINT4D;
  PCL_ADD_NORMAL4D;
  PCL_ADD_RGB;
  std::uint16_t label;
  std::uint32_t instance;
  float s_sem;   ///< semantic uncertainty score in [0, 1]
  float s_geom;  ///< geometric uncertainty score in [0, 1]
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

using LidarCloud = pcl::PointCloud<LidarPoint>;
using LabelledCloud = pcl::PointCloud<LabelledPoint>;

/// Every point of `in`, unlabelled (kNoLabel, no instance, no views), `index` = position.
SEMESH_API void toUnlabelled(const LidarCloud& in, LabelledCloud& out);

}  // namespace semesh

POINT_CLOUD_REGISTER_POINT_STRUCT(semesh::LidarPoint,
    (float, x, x)(float, y, y)(float, z, z)(float, intensity, intensity)
    (std::int32_t, t_ns, t_ns)(std::uint16_t, ring, ring))

POINT_CLOUD_REGISTER_POINT_STRUCT(semesh::LabelledPoint,
    (float, x, x)(float, y, y)(float, z, z)(float, intensity, intensity)
    (std::int32_t, t_ns, t_ns)(std::uint16_t, ring, ring)(std::uint16_t, label, label)
    (std::uint32_t, instance, instance)(float, confidence, confidence)
    (std::uint32_t, index, index)(std::uint8_t, views, views))

POINT_CLOUD_REGISTER_POINT_STRUCT(semesh::MeshVertex,
    (float, x, x)(float, y, y)(float, z, z)
    (float, normal_x, normal_x)(float, normal_y, normal_y)(float, normal_z, normal_z)
    (float, rgb, rgb)(std::uint16_t, label, label)(std::uint32_t, instance, instance)
    (float, s_sem, s_sem)(float, s_geom, s_geom))
