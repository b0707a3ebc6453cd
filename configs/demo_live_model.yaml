# The demo with a segmentation network in the loop: each camera frame goes through the
# shipped stand-in model (models/sim_hall_segmenter.onnx, trained on other simulated
# halls; see docs/segmentation_models.md) instead of masks read from disk. The only
# difference from demo.yaml is the `masks:` line; with a real model, point `model:` at
# its ONNX file and set its input size, normalisation and classes.
#   build/bin/semesh run configs/demo_live_model.yaml --out out/demo_live_model
vars:
  recording: ../build/demo/recording   # a `semesh sim` recording; elsewhere: --set vars.recording=DIR
name: demo_live_model
description: simulated hall; LiDAR-inertial odometry, masks from an ONNX network run on each frame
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
masks: {plugin: onnx_segmenter, model: ../models/sim_hall_segmenter.onnx, class_ids: [0, 3, 5, 8, 38, 42, 53, 69]}
filters:
  - {plugin: mask_erosion}
  - {plugin: boundary_distance}
  - {plugin: depth_discontinuity}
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
