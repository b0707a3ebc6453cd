# Class-adaptive resolution on three simulated halls it was not tuned on (seeds 71-73, 20 s,
# model-like masks, the pipeline's own lio odometry; bench/fine_level.sh simulates them and
# runs this): the demo pipeline with one voxel size, with the finer level where the map
# labels a `resolution: fine` class, and without semantics. Completeness at 10 cm of the
# ground truth the LiDAR observed (within 10 cm of its noise-free hits, gt_observed.ply),
# overall and per class (railing, column) in each run's result; docs/thin_structures.md
# has the table.
base: ../demo.yaml
recordings:
  - name: seed71
    set: [source.path=../../build/bench/fine/seed71/recording.bag, masks.path=../../build/bench/fine/seed71/masks,
          calibration.camchain=../../build/bench/fine/seed71/camchain.yaml, calibration.lidar_imu=../../build/bench/fine/seed71/lidar_imu.yaml]
    gt: ../../build/bench/fine/seed71/gt_mesh.ply
    gt_trajectory: ../../build/bench/fine/seed71/gt_trajectory.tum
    gt_labels: ../../build/bench/fine/seed71/gt_labels
    gt_observed: ../../build/bench/fine/seed71/gt_observed.ply
  - name: seed72
    set: [source.path=../../build/bench/fine/seed72/recording.bag, masks.path=../../build/bench/fine/seed72/masks,
          calibration.camchain=../../build/bench/fine/seed72/camchain.yaml, calibration.lidar_imu=../../build/bench/fine/seed72/lidar_imu.yaml]
    gt: ../../build/bench/fine/seed72/gt_mesh.ply
    gt_trajectory: ../../build/bench/fine/seed72/gt_trajectory.tum
    gt_labels: ../../build/bench/fine/seed72/gt_labels
    gt_observed: ../../build/bench/fine/seed72/gt_observed.ply
  - name: seed73
    set: [source.path=../../build/bench/fine/seed73/recording.bag, masks.path=../../build/bench/fine/seed73/masks,
          calibration.camchain=../../build/bench/fine/seed73/camchain.yaml, calibration.lidar_imu=../../build/bench/fine/seed73/lidar_imu.yaml]
    gt: ../../build/bench/fine/seed73/gt_mesh.ply
    gt_trajectory: ../../build/bench/fine/seed73/gt_trajectory.tum
    gt_labels: ../../build/bench/fine/seed73/gt_labels
    gt_observed: ../../build/bench/fine/seed73/gt_observed.ply
variants:
  - {name: one_level, set: [integrator.fine_level=false]}
  - {name: fine_level, set: [integrator.fine_level=true]}
  - {name: semantics_off, set: [integrator.semantics=false]}
labels: [railing, column]
eval: {samples: 500000, dmax: 1.0, tau: 0.10, thresholds: [0.05, 0.10], observed_voxel: 0.2, distance: surface}
