#pragma once
// Sample points as a PCL cloud, for PCL's k-d tree and ICP.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "semesh/eval/mesh_metrics.hpp"

namespace semesh::eval {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<SamplePoint>& pts) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->points.reserve(pts.size());
  for (const SamplePoint& s : pts) c->points.emplace_back(s.p.x(), s.p.y(), s.p.z());
  c->width = static_cast<std::uint32_t>(c->points.size());
  c->height = 1;
  return c;
}

}  // namespace semesh::eval
