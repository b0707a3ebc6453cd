# paper_table1 on three simulated halls (seeds 1-3); bench/paper_table1_seeds.sh writes the
# recordings to build/bench/seed<N> and runs this grid.
base: tsdf_semantic_full.yaml
recordings:
  - name: seed1
    set: [source.path=../../build/bench/seed1/recording.bag, masks.path=../../build/bench/seed1/masks,
          calibration.camchain=../../build/bench/seed1/camchain.yaml, calibration.lidar_imu=../../build/bench/seed1/lidar_imu.yaml,
          odometry.path=../../build/bench/seed1/gt_trajectory.tum]
    gt: ../../build/bench/seed1/gt_points.ply
  - name: seed2
    set: [source.path=../../build/bench/seed2/recording.bag, masks.path=../../build/bench/seed2/masks,
          calibration.camchain=../../build/bench/seed2/camchain.yaml, calibration.lidar_imu=../../build/bench/seed2/lidar_imu.yaml,
          odometry.path=../../build/bench/seed2/gt_trajectory.tum]
    gt: ../../build/bench/seed2/gt_points.ply
  - name: seed3
    set: [source.path=../../build/bench/seed3/recording.bag, masks.path=../../build/bench/seed3/masks,
          calibration.camchain=../../build/bench/seed3/camchain.yaml, calibration.lidar_imu=../../build/bench/seed3/lidar_imu.yaml,
          odometry.path=../../build/bench/seed3/gt_trajectory.tum]
    gt: ../../build/bench/seed3/gt_points.ply
variants:
  - {name: geometry_only, set: [integrator.semantics=false]}
  - {name: semantic_full, set: []}
  - {name: paper_normalization, set: [integrator.normalization=paper]}
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.03, 0.05, 0.10, 0.20, 0.30], observed_voxel: 0.2}
