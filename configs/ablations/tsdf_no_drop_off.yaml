# No behind-surface weight drop-off (eq. 4a).
base: tsdf_semantic_full.yaml
set:
  - integrator.drop_off=false
