# The demo pipeline, on a recording made by `semesh sim` (the README's first command
# writes one to build/demo/recording). The recording folder is named once, in `vars`, so
# another recording in the same formats (or this file installed elsewhere) is one --set away:
#   semesh sim --out REC && semesh run configs/demo.yaml --set vars.recording=REC
# Ground-truth poses instead of the odometry:
#   --set odometry.plugin=trajectory_file --set odometry.path=REC/gt_trajectory.tum
vars:
  recording: ../build/demo/recording   # a `semesh sim` recording; elsewhere: --set vars.recording=DIR
name: demo
description: simulated hall; LiDAR-inertial odometry, imperfect panoptic masks
calibration:
  camchain: ${recording}/camchain.yaml
  lidar_imu: ${recording}/lidar_imu.yaml
classes: ade20k
source:
  plugin: rosbag
  path: ${recording}/recording.bag
  topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw/compressed]}
odometry:
  plugin: lio
masks:
  plugin: coco_panoptic
  path: ${recording}/masks
filters:
  - {plugin: mask_erosion}
  - {plugin: boundary_distance}
  - {plugin: depth_discontinuity}
  - {plugin: thin_segments}     # railings, posts: the filters above leave them whole, this one tests them
transfer:
  plugin: direct_projection
  write_labelled: true
map:
  voxel_size: 0.1      # the voxel-block map every stage works on
integrator:
  plugin: semantic_tsdf
uncertainty:
  plugin: uncertainty
mesher:
  plugin: marching_cubes
# No exporters given: the run writes mesh.ply and mesh.usda into --out.
