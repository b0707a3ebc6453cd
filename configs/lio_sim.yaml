# LiDAR-inertial odometry alone on a `semesh sim` recording (no cameras needed):
#   semesh run configs/lio_sim.yaml --set source.path=REC/recording.bag \
#     --set calibration.lidar_imu=REC/lidar_imu.yaml --out OUT
#   semesh eval traj --est OUT/trajectory.tum --gt REC/gt_trajectory.tum
name: lio_sim
calibration:
  lidar_imu: ../build/demo/recording/lidar_imu.yaml
source:
  plugin: rosbag
  path: ../build/demo/recording/recording.bag
  topics: {lidar: /os_cloud_node/points, imu: /imu/data}
odometry:
  plugin: lio
