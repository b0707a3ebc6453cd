# The paper's table 1 as an ablation grid: the geometry-only baseline (fixed truncation,
# no labels: Voxblox-like), the full label-aware TSDF, the paper's own class rules, and
# each semantic component off.
#   build/bin/semesh ablate configs/ablations/paper_table1.yaml --out out/table1
# Recordings: the demo's (./scripts/demo.sh writes it); add more with their own `set`
# (source.path, masks.path, calibration.*, odometry.path) and ground truth.
# Distances are measured to the ground truth's triangles (eval.distance: surface); with a
# point-cloud ground truth (a TLS scan) use distance: points, the paper's protocol.
base: tsdf_semantic_full.yaml
recordings:
  - name: demo_hall
    set: []
    gt: ../../build/demo/recording/gt_mesh.ply
variants:
  - {name: geometry_only, set: [integrator.semantics=false]}
  - {name: semantic_full, set: []}
  - {name: paper_class_rules, set: [classes=../classes/paper_multipliers.yaml, "integrator.range_multipliers=[1,1.2,1.5]"]}
  - {name: no_dynamic_truncation, set: [integrator.dynamic_truncation=false]}
  - {name: no_class_drop_off, set: [integrator.class_drop_off=false]}
  - {name: no_drop_off, set: [integrator.drop_off=false]}
  - {name: no_sparsity, set: [integrator.sparsity_gamma=1]}
  - {name: no_scores, set: [integrator.use_scores=false]}
  - {name: exact_masks, set: [masks.path=../../build/demo/recording/masks_gt]}
eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.03, 0.05, 0.10, 0.20, 0.30], observed_voxel: 0.2, distance: surface}
