#pragma once
// Ray casting against a Scene with Embree (Debian's libembree3).
//
// Debian builds Embree with ray masks enabled: a ray whose mask is 0 misses everything,
// so every ray here carries mask 0xFFFFFFFF.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "semesh/sim/scene.hpp"

struct RTCDeviceTy;
struct RTCSceneTy;

namespace semesh::sim {

struct Hit {
  float distance = -1.0f;  ///< < 0: no hit
  std::uint32_t triangle = 0;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  ///< unit geometric normal, facing the ray origin
  bool hit() const { return distance >= 0.0f; }
};

class RayCaster {
 public:
  explicit RayCaster(const Scene& scene);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  Hit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_range) const;
  /// Casts many rays in parallel (TBB); results in input order.
  void castMany(const std::vector<Eigen::Vector3f>& origins, const std::vector<Eigen::Vector3f>& directions,
                float max_range, std::vector<Hit>& hits) const;

 private:
  const Scene& scene_;
  RTCDeviceTy* device_ = nullptr;
  RTCSceneTy* rtc_scene_ = nullptr;
};

}  // namespace semesh::sim
