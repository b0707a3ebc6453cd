# The instance layer on three simulated halls none of its rules were tuned on (seeds 81-83,
# 20 s, model-like masks, the pipeline's own lio odometry; bench/instances.sh simulates
# them and runs this): panoptic quality and objects whole per variant, with the geometry.
base: ../demo.yaml
recordings:
  - name: seed81
    set: [source.path=../../build/bench/instances/seed81/recording.bag, masks.path=../../build/bench/instances/seed81/masks,
          calibration.camchain=../../build/bench/instances/seed81/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed81/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed81/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed81/gt_trajectory.tum
  - name: seed82
    set: [source.path=../../build/bench/instances/seed82/recording.bag, masks.path=../../build/bench/instances/seed82/masks,
          calibration.camchain=../../build/bench/instances/seed82/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed82/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed82/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed82/gt_trajectory.tum
  - name: seed83
    set: [source.path=../../build/bench/instances/seed83/recording.bag, masks.path=../../build/bench/instances/seed83/masks,
          calibration.camchain=../../build/bench/instances/seed83/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed83/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed83/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed83/gt_trajectory.tum
variants:
  - {name: instances_full, set: []}
  - {name: no_facing_check, set: [integrator.facing_check=false]}
  - {name: no_segment_vetting, set: [integrator.segment_vetting=false]}
  - {name: no_label_islands, set: [integrator.label_island_voxels=0]}
  - {name: no_remainder_folding, set: [integrator.remainder_folding=false]}
  - {name: no_final_rules, set: [integrator.facing_check=false, integrator.segment_vetting=false, integrator.label_island_voxels=0, integrator.remainder_folding=false]}
  - {name: no_fragment_folding, set: [integrator.fragment_folding=false]}
  - {name: no_containment, set: [integrator.instance_merge_containment=0]}
  - {name: stuff_instances, set: [integrator.stuff_instances=true]}
  - {name: no_consolidation, set: [integrator.consolidation=false, integrator.fragment_folding=false]}
panoptic: true
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2, distance: surface}
