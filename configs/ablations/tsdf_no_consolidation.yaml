# Instances assigned but never merged.
base: tsdf_semantic_full.yaml
set:
  - integrator.consolidation=false
