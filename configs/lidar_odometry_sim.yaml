# LiDAR-only odometry alone on a `semesh sim` recording, its IMU ignored:
#   semesh run configs/lidar_odometry_sim.yaml --set vars.recording=REC --out OUT
#   semesh eval traj --est OUT/trajectory.tum --gt REC/gt_trajectory.tum
vars:
  recording: ../build/demo/recording   # a `semesh sim` recording; elsewhere: --set vars.recording=DIR
name: lidar_odometry_sim
calibration:
  lidar_imu: ${recording}/lidar_imu.yaml
source:
  plugin: rosbag
  path: ${recording}/recording.bag
  topics: {lidar: /os_cloud_node/points}
  lidar_only: true
odometry:
  plugin: lidar_odometry
