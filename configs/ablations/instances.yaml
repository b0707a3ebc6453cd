# The instance layer on three simulated halls none of its rules were tuned on (seeds 41-43,
# 20 s, model-like masks, the pipeline's own lio odometry; bench/instances.sh simulates
# them and runs this): panoptic quality and objects whole per variant, with the geometry.
base: ../demo.yaml
recordings:
  - name: seed41
    set: [source.path=../../build/bench/instances/seed41/recording.bag, masks.path=../../build/bench/instances/seed41/masks,
          calibration.camchain=../../build/bench/instances/seed41/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed41/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed41/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed41/gt_trajectory.tum
  - name: seed42
    set: [source.path=../../build/bench/instances/seed42/recording.bag, masks.path=../../build/bench/instances/seed42/masks,
          calibration.camchain=../../build/bench/instances/seed42/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed42/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed42/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed42/gt_trajectory.tum
  - name: seed43
    set: [source.path=../../build/bench/instances/seed43/recording.bag, masks.path=../../build/bench/instances/seed43/masks,
          calibration.camchain=../../build/bench/instances/seed43/camchain.yaml, calibration.lidar_imu=../../build/bench/instances/seed43/lidar_imu.yaml,
          transfer.write_labelled=false]
    gt: ../../build/bench/instances/seed43/gt_mesh.ply
    gt_trajectory: ../../build/bench/instances/seed43/gt_trajectory.tum
variants:
  - {name: instances_full, set: []}
  - {name: no_fragment_folding, set: [integrator.fragment_folding=false]}
  - {name: no_containment, set: [integrator.instance_merge_containment=0]}
  - {name: stuff_instances, set: [integrator.stuff_instances=true]}
  - {name: no_consolidation, set: [integrator.consolidation=false, integrator.fragment_folding=false]}
panoptic: true
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2, distance: surface}
