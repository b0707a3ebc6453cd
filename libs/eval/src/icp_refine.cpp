// ICP refinement for `semesh eval mesh`, in its own file because PCL's ICP templates trip
// GCC 12's -Warray-bounds on Eigen's SSE loads when instantiated (a false positive inside
// PCL's code); the warning is silenced for this file only.
#pragma GCC diagnostic ignored "-Warray-bounds"

#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include "semesh/eval/mesh_metrics.hpp"
#include "pcl_cloud.hpp"
#include "semesh/errors.hpp"

namespace semesh::eval {


Eigen::Matrix4d refineWithIcp(const std::vector<SamplePoint>& reconstruction, const std::vector<SamplePoint>& gt,
                              const Eigen::Matrix4d& initial, double max_correspondence) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(toCloud(voxelDownsample(reconstruction, 0.05)));
  icp.setInputTarget(toCloud(voxelDownsample(gt, 0.05)));
  icp.setMaxCorrespondenceDistance(max_correspondence);
  icp.setMaximumIterations(50);
  icp.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned, initial.cast<float>());
  if (!icp.hasConverged()) throw Error("ICP did not converge; give a better initial alignment (--align FILE)");
  return icp.getFinalTransformation().cast<double>();
}

}  // namespace semesh::eval
