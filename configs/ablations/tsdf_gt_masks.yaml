# The full label-aware TSDF with the simulator's exact masks: what the semantics buy when the labels are right.
base: tsdf_semantic_full.yaml
set:
  - masks.path=../../build/demo/recording/masks_gt
