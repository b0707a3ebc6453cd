#include "semesh/sim/raycaster.hpp"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <limits>

#include "semesh/errors.hpp"

namespace semesh::sim {

RayCaster::RayCaster(const Scene& scene) : scene_(scene) {
  device_ = rtcNewDevice("threads=1");  // parallelism comes from TBB over rays
  if (!device_) throw Error("Embree: cannot create a device");
  rtc_scene_ = rtcNewScene(device_);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), scene.vertices.size()));
  for (std::size_t i = 0; i < scene.vertices.size(); ++i) {
    v[3 * i] = scene.vertices[i].x();
    v[3 * i + 1] = scene.vertices[i].y();
    v[3 * i + 2] = scene.vertices[i].z();
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), scene.triangles.size()));
  for (std::size_t i = 0; i < scene.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + static_cast<std::size_t>(k)] = static_cast<unsigned>(scene.triangles[i][k]);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(rtc_scene_, geom);
  rtcReleaseGeometry(geom);
  rtcSetSceneBuildQuality(rtc_scene_, RTC_BUILD_QUALITY_HIGH);
  rtcCommitScene(rtc_scene_);
}

RayCaster::~RayCaster() {
  if (rtc_scene_) rtcReleaseScene(rtc_scene_);
  if (device_) rtcReleaseDevice(device_);
}

Hit RayCaster::cast(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float max_range) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = max_range;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;  // see the header: a 0 mask misses everything on Debian
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(rtc_scene_, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.distance = rh.ray.tfar;
  h.triangle = rh.hit.primID;
  Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  n.normalize();
  if (n.dot(d) > 0) n = -n;
  h.normal = n;
  return h;
}

void RayCaster::castMany(const std::vector<Eigen::Vector3f>& origins, const std::vector<Eigen::Vector3f>& dirs,
                         float max_range, std::vector<Hit>& hits) const {
  hits.resize(dirs.size());
  const bool one_origin = origins.size() == 1;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, dirs.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) hits[i] = cast(one_origin ? origins[0] : origins[i], dirs[i], max_range);
  });
}

}  // namespace semesh::sim
