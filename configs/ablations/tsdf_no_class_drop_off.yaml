# Labels fused and truncation by class, but every class keeps the behind-surface drop-off
# (eq. 4a), floors and ceilings included.
base: tsdf_semantic_full.yaml
set:
  - integrator.class_drop_off=false
