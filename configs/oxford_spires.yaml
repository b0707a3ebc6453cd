# Oxford Spires (ori-drs/oxford_spires_dataset): a Hesai QT64, an Alphasense IMU and three
# 1440x1080 fisheye cameras. Topics from oxspires_tools/dataset.py; calibration converted
# from configs/sensor.yaml (see oxford_spires/camchain.yaml, lidar_imu.yaml).
#   semesh run configs/oxford_spires.yaml --set source.path=christ-church-02.bag \
#     --set odometry.path=poses.tum --set masks.path=masks/
name: oxford_spires
calibration:
  camchain: oxford_spires/camchain.yaml   # cam0 front, cam1 left, cam2 right (equidistant)
  lidar_imu: oxford_spires/lidar_imu.yaml
classes: ade20k
source:
  plugin: rosbag
  path: spires.bag
  # Hesai clouds carry a float64 absolute `timestamp` per point.
  topics:
    lidar: /hesai/pandar
    imu: /alphasense_driver_ros/imu
    cameras: [/alphasense_driver_ros/cam0/debayered/image/compressed,
              /alphasense_driver_ros/cam1/debayered/image/compressed,
              /alphasense_driver_ros/cam2/debayered/image/compressed]
odometry:
  plugin: trajectory_file
  path: poses.tum
  frame: imu
masks:
  plugin: coco_panoptic
  path: masks   # masks/cam0, masks/cam1, masks/cam2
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
