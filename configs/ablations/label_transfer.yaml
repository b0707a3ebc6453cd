# Label-transfer ablation base (bench/label_transfer.sh): ground-truth poses, model-like
# masks, every filter present but off; variants switch them on with --set.
name: label_transfer_ablation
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
  - {plugin: mask_erosion, enabled: false}
  - {plugin: boundary_distance, enabled: false}
  - {plugin: depth_discontinuity, enabled: false}
transfer:
  plugin: direct_projection
  write_labelled: true
