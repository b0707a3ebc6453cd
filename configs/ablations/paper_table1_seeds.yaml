# paper_table1 on three simulated halls (seeds 2-4; seed 1, the demo's hall, is the one the
# class rules were chosen on), 60 s each, 32 beams, model-like masks, ground-truth poses.
# bench/paper_table1_seeds.sh writes the recordings to build/bench/table1/seed<N> and runs
# this grid. Besides table 1's rows: both methods at a 2-voxel base truncation, to show
# the gain is not just a narrower band.
base: tsdf_semantic_full.yaml
recordings:
  - name: seed2
    set: [source.path=../../build/bench/table1/seed2/recording.bag, masks.path=../../build/bench/table1/seed2/masks,
          calibration.camchain=../../build/bench/table1/seed2/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed2/lidar_imu.yaml,
          odometry.path=../../build/bench/table1/seed2/gt_trajectory.tum]
    gt: ../../build/bench/table1/seed2/gt_mesh.ply
  - name: seed3
    set: [source.path=../../build/bench/table1/seed3/recording.bag, masks.path=../../build/bench/table1/seed3/masks,
          calibration.camchain=../../build/bench/table1/seed3/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed3/lidar_imu.yaml,
          odometry.path=../../build/bench/table1/seed3/gt_trajectory.tum]
    gt: ../../build/bench/table1/seed3/gt_mesh.ply
  - name: seed4
    set: [source.path=../../build/bench/table1/seed4/recording.bag, masks.path=../../build/bench/table1/seed4/masks,
          calibration.camchain=../../build/bench/table1/seed4/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed4/lidar_imu.yaml,
          odometry.path=../../build/bench/table1/seed4/gt_trajectory.tum]
    gt: ../../build/bench/table1/seed4/gt_mesh.ply
variants:
  - {name: geometry_only, set: [integrator.semantics=false]}
  - {name: semantic_full, set: []}
  - {name: paper_class_rules, set: [classes=../classes/paper_multipliers.yaml, "integrator.range_multipliers=[1,1.2,1.5]"]}
  - {name: no_class_drop_off, set: [integrator.class_drop_off=false]}
  - {name: no_dynamic_truncation, set: [integrator.dynamic_truncation=false]}
  - {name: geometry_only_mu2, set: [integrator.semantics=false, integrator.truncation_voxels=2]}
  - {name: semantic_full_mu2, set: [integrator.truncation_voxels=2]}
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.03, 0.05, 0.10, 0.20, 0.30], observed_voxel: 0.2, distance: surface}
