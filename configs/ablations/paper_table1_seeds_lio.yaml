# paper_table1 with the pipeline's own odometry (lio) instead of ground-truth poses, on the
# halls of paper_table1_seeds.yaml (bench/paper_table1_seeds.sh simulates them; run this
# after it): the integrator's rules against the baseline when poses drift a little.
base: ../demo.yaml
recordings:
  - name: seed2
    set: [source.path=../../build/bench/table1/seed2/recording.bag, masks.path=../../build/bench/table1/seed2/masks,
          calibration.camchain=../../build/bench/table1/seed2/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed2/lidar_imu.yaml, transfer.write_labelled=false]
    gt: ../../build/bench/table1/seed2/gt_mesh.ply
    gt_trajectory: ../../build/bench/table1/seed2/gt_trajectory.tum
  - name: seed3
    set: [source.path=../../build/bench/table1/seed3/recording.bag, masks.path=../../build/bench/table1/seed3/masks,
          calibration.camchain=../../build/bench/table1/seed3/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed3/lidar_imu.yaml, transfer.write_labelled=false]
    gt: ../../build/bench/table1/seed3/gt_mesh.ply
    gt_trajectory: ../../build/bench/table1/seed3/gt_trajectory.tum
  - name: seed4
    set: [source.path=../../build/bench/table1/seed4/recording.bag, masks.path=../../build/bench/table1/seed4/masks,
          calibration.camchain=../../build/bench/table1/seed4/camchain.yaml, calibration.lidar_imu=../../build/bench/table1/seed4/lidar_imu.yaml, transfer.write_labelled=false]
    gt: ../../build/bench/table1/seed4/gt_mesh.ply
    gt_trajectory: ../../build/bench/table1/seed4/gt_trajectory.tum
variants:
  - {name: geometry_only, set: [integrator.semantics=false]}
  - {name: semantic_full, set: []}
  - {name: paper_class_rules, set: [classes=../classes/paper_multipliers.yaml, "integrator.range_multipliers=[1,1.2,1.5]"]}
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.03, 0.05, 0.10, 0.20, 0.30], observed_voxel: 0.2, distance: surface}
