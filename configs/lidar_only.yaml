# A mesh from any bag with a LiDAR topic and nothing else (no IMU, no cameras): poses
# from lidar_odometry, geometry-only fusion. Here on the real Luminar bag in ../shared:
#   semesh run configs/lidar_only.yaml --out OUT
# For your own bag: --set source.path=YOUR.bag --set source.topics.lidar=/your/points
# (`semesh info YOUR.bag` lists the topics and says which point fields carry time).
name: lidar_only
description: LiDAR-only odometry and geometry-only TSDF meshing
source:
  plugin: rosbag
  path: ../../shared/data/embag-luminar-bag/test.bag
  topics: {lidar: /luminar_pointcloud}
  lidar_only: true
odometry:
  plugin: lidar_odometry
map:
  voxel_size: 0.2
integrator:
  plugin: semantic_tsdf
mesher:
  plugin: marching_cubes
