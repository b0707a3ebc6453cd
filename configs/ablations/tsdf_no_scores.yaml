# Label increments not scaled by the mask scores.
base: tsdf_semantic_full.yaml
set:
  - integrator.use_scores=false
