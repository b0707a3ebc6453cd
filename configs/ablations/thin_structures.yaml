# The thin-structure label rules on three simulated halls none of them were tuned on (seeds
# 51-53, 20 s, model-like masks, the pipeline's own lio odometry; bench/thin_structures.sh
# simulates them and runs this): each rule switched off in turn, then all of them (the
# filters as they were before the rules), and the map's share rule switched on. Labels of the transfer and of the finished map,
# overall and for the railing; the geometry beside them. docs/thin_structures.md has the table.
base: ../demo.yaml
recordings:
  - name: seed51
    set: [source.path=../../build/bench/thin/seed51/recording.bag, masks.path=../../build/bench/thin/seed51/masks,
          calibration.camchain=../../build/bench/thin/seed51/camchain.yaml, calibration.lidar_imu=../../build/bench/thin/seed51/lidar_imu.yaml]
    gt: ../../build/bench/thin/seed51/gt_mesh.ply
    gt_trajectory: ../../build/bench/thin/seed51/gt_trajectory.tum
    gt_labels: ../../build/bench/thin/seed51/gt_labels
  - name: seed52
    set: [source.path=../../build/bench/thin/seed52/recording.bag, masks.path=../../build/bench/thin/seed52/masks,
          calibration.camchain=../../build/bench/thin/seed52/camchain.yaml, calibration.lidar_imu=../../build/bench/thin/seed52/lidar_imu.yaml]
    gt: ../../build/bench/thin/seed52/gt_mesh.ply
    gt_trajectory: ../../build/bench/thin/seed52/gt_trajectory.tum
    gt_labels: ../../build/bench/thin/seed52/gt_labels
  - name: seed53
    set: [source.path=../../build/bench/thin/seed53/recording.bag, masks.path=../../build/bench/thin/seed53/masks,
          calibration.camchain=../../build/bench/thin/seed53/camchain.yaml, calibration.lidar_imu=../../build/bench/thin/seed53/lidar_imu.yaml]
    gt: ../../build/bench/thin/seed53/gt_mesh.ply
    gt_trajectory: ../../build/bench/thin/seed53/gt_trajectory.tum
    gt_labels: ../../build/bench/thin/seed53/gt_labels
variants:
  - {name: thin_rules, set: []}
  - {name: map_share_0.4, set: [integrator.thin_label_share=0.4]}
  - {name: no_bleed_check, set: [filters.depth_discontinuity.bleed_check=false]}
  - {name: no_thin_segments, set: [filters.thin_segments.enabled=false]}
  - {name: no_thin_rules, set: [filters.mask_erosion.keep_thin=false, filters.boundary_distance.keep_thin=false,
                               filters.depth_discontinuity.bleed_check=false, filters.thin_segments.enabled=false,
                               integrator.thin_label_share=0]}
labels: [railing]
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2, distance: surface}
