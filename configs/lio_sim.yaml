# LiDAR-inertial odometry alone on a `semesh sim` recording (no cameras needed):
#   semesh run configs/lio_sim.yaml --set vars.recording=REC --out OUT
#   semesh eval traj --est OUT/trajectory.tum --gt REC/gt_trajectory.tum
vars:
  recording: ../build/demo/recording   # a `semesh sim` recording; elsewhere: --set vars.recording=DIR
name: lio_sim
calibration:
  lidar_imu: ${recording}/lidar_imu.yaml
source:
  plugin: rosbag
  path: ${recording}/recording.bag
  topics: {lidar: /os_cloud_node/points, imu: /imu/data}
odometry:
  plugin: lio
