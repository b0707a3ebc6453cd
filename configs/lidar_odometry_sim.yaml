# LiDAR-only odometry alone on a `semesh sim` recording, its IMU ignored:
#   semesh run configs/lidar_odometry_sim.yaml --set source.path=REC/recording.bag \
#     --set calibration.lidar_imu=REC/lidar_imu.yaml --out OUT
#   semesh eval traj --est OUT/trajectory.tum --gt REC/gt_trajectory.tum
name: lidar_odometry_sim
calibration:
  lidar_imu: ../build/demo/recording/lidar_imu.yaml
source:
  plugin: rosbag
  path: ../build/demo/recording/recording.bag
  topics: {lidar: /os_cloud_node/points}
  lidar_only: true
odometry:
  plugin: lidar_odometry
