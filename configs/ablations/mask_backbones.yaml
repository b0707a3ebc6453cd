# Mask backbones as an ablation grid: the same label-aware TSDF (ground-truth poses) with
# the simulator's exact masks, its imperfect masks, and the shipped stand-in network run
# on every frame (onnx_segmenter). Swapping the backbone is the `masks.plugin` line.
#   build/bin/semesh ablate configs/ablations/mask_backbones.yaml --out out/mask_backbones
base: tsdf_semantic_full.yaml
recordings:
  - name: demo_hall
    set: []
    gt: ../../build/demo/recording/gt_points.ply
variants:
  - {name: exact_masks, set: [masks.path=../../build/demo/recording/masks_gt]}
  - {name: simulator_masks, set: []}
  - name: live_model
    set: [masks.plugin=onnx_segmenter, masks.model=../../models/sim_hall_segmenter.onnx, "masks.class_ids=[0, 3, 5, 8, 38, 42, 53, 69]"]
eval: {samples: 300000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2}
