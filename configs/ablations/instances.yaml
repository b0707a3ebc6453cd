# The instance layer on three simulated halls none of its rules were tuned on (seeds 91-93,
# 20 s, model-like masks, the pipeline's own lio odometry; bench/instances.sh simulates
# them and runs this): panoptic quality and objects whole per variant, with the geometry.
base: ../demo.yaml
recordings:
  - name: seed91
    set: [source.path=../../build/bench/instances/seed91/recording.bag, masks.path=../../build/bench/instances/seed91/masks,
          calibration.camchain=../../build/bench/instances/seed91/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed91/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed91/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed91/gt_trajectory.tum
  - name: seed92
    set: [source.path=../../build/bench/instances/seed92/recording.bag, masks.path=../../build/bench/instances/seed92/masks,
          calibration.camchain=../../build/bench/instances/seed92/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed92/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed92/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed92/gt_trajectory.tum
  - name: seed93
    set: [source.path=../../build/bench/instances/seed93/recording.bag, masks.path=../../build/bench/instances/seed93/masks,
          calibration.camchain=../../build/bench/instances/seed93/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed93/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed93/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed93/gt_trajectory.tum
variants:
  - {name: instances_full, set: []}
  - {name: no_min_areas, set: [integrator.min_object_area=0, integrator.min_stuff_area=0]}
  - {name: no_facing_check, set: [integrator.facing_check=false]}
  - {name: no_segment_vetting, set: [integrator.segment_vetting=false]}
  - {name: no_label_islands, set: [integrator.label_island_voxels=0]}
  - {name: no_remainder_folding, set: [integrator.remainder_folding=false]}
  - {name: no_final_rules, set: [integrator.min_object_area=0, integrator.min_stuff_area=0, integrator.facing_check=false, integrator.segment_vetting=false, integrator.label_island_voxels=0, integrator.remainder_folding=false]}
  - {name: no_fragment_folding, set: [integrator.fragment_folding=false]}
  - {name: no_containment, set: [integrator.instance_merge_containment=0]}
  - {name: stuff_instances, set: [integrator.stuff_instances=true]}
  - {name: no_consolidation, set: [integrator.consolidation=false, integrator.fragment_folding=false]}
panoptic: true
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2, distance: surface}
