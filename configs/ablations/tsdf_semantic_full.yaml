# Integrator ablation base: the demo recording with ground-truth poses (so that only the
# integrator differs), the simulator's model-like masks, the full label-aware TSDF. Each
# tsdf_no_*.yaml and tsdf_geometry_only.yaml switches one component off with `set`.
#   semesh run configs/ablations/tsdf_no_dynamic_truncation.yaml --out out/no_dyn
name: tsdf_semantic_full
calibration:
  camchain: ../../build/demo/recording/camchain.yaml
  lidar_imu: ../../build/demo/recording/lidar_imu.yaml
source:
  plugin: rosbag
  path: ../../build/demo/recording/recording.bag
  topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw/compressed]}
odometry:
  plugin: trajectory_file
  path: ../../build/demo/recording/gt_trajectory.tum
masks:
  plugin: coco_panoptic
  path: ../../build/demo/recording/masks
filters:
  - {plugin: mask_erosion}
  - {plugin: boundary_distance}
  - {plugin: depth_discontinuity}
transfer:
  plugin: direct_projection
map:
  voxel_size: 0.1      # the voxel-block map every stage works on
integrator:
  plugin: semantic_tsdf
  semantics: true
uncertainty:
  plugin: uncertainty
mesher:
  plugin: marching_cubes
