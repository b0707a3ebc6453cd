# A KITTI odometry sequence (SemanticKITTI's too) as it is distributed, with no other file:
#   semesh run configs/kitti.yaml --set vars.sequence=dataset/sequences/00 --out OUT
# The folder source sees velodyne/ and reads velodyne/*.bin stamped by times.txt, without
# per-point times (KITTI's scans are motion-compensated already); trajectory_file reads
# the KITTI poses, finds times.txt and calib.txt beside them and turns the left camera's
# poses into the LiDAR's with calib.txt's Tr (`semesh info SEQUENCE` shows what it finds).
# The odometry benchmark keeps its ground truth apart, in poses/NN.txt:
#   --set 'odometry.path=dataset/poses/00.txt' --set 'odometry.times=${sequence}/times.txt' \
#   --set 'odometry.calib=${sequence}/calib.txt'
# Poses of your own, already the LiDAR's (KISS-ICP writes those): --set odometry.frame=lidar
vars:
  sequence: kitti/sequences/00
name: kitti
description: KITTI sequence, poses from its poses.txt, geometry-only TSDF meshing
source: {plugin: folder, path: '${sequence}', max_range: 60}
odometry: {plugin: trajectory_file, path: '${sequence}/poses.txt'}
map:
  voxel_size: 0.2   # outdoor street scale
integrator:
  plugin: semantic_tsdf
mesher:
  plugin: marching_cubes
