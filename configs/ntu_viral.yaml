# NTU VIRAL (ntu-aris/ntu_viral_dataset): a UAV with two Ouster OS1-16, a VN100 IMU and two
# 752x480 mono cameras. Topic names from the dataset's sensors_and_usage.md; calibration
# converted from the dataset author's files (see ntu_viral/camchain.yaml, lidar_imu.yaml).
#   semesh run configs/ntu_viral.yaml --set source.path=eee_01.bag --set odometry.path=poses.tum \
#     --set masks.path=masks/
# Poses: a trajectory estimated elsewhere (e.g. FAST-LIO2's), as TUM, IMU frame in world.
name: ntu_viral
calibration:
  camchain: ntu_viral/camchain.yaml   # cam0 = left, cam1 = right (radtan)
  lidar_imu: ntu_viral/lidar_imu.yaml # horizontal OS1-16 (/os1_cloud_node1) to the VN100
classes: ade20k
source:
  plugin: rosbag
  path: eee_01.bag
  # /imu/imu is the VN100 at 385 Hz; the Ouster's own IMUs are /os1_cloud_node{1,2}/imu.
  # Ouster clouds carry x y z intensity t reflectivity ring noise range; `t` is per-point ns.
  topics: {lidar: /os1_cloud_node1/points, imu: /imu/imu, cameras: [/left/image_raw, /right/image_raw]}
  min_range: 0.5  # the UAV's own frame is within half a metre (SLICT uses 0.5 too)
odometry:
  plugin: trajectory_file
  path: poses.tum
  frame: imu
masks:
  plugin: coco_panoptic
  path: masks
filters:
  - {plugin: mask_erosion}
  - {plugin: boundary_distance}
  - {plugin: depth_discontinuity}
  - {plugin: thin_segments}
transfer:
  plugin: direct_projection
map:
  voxel_size: 0.1
integrator:
  plugin: semantic_tsdf
uncertainty:
  plugin: uncertainty
mesher:
  plugin: marching_cubes
# No exporters given: the run writes mesh.ply and mesh.usda into --out.
