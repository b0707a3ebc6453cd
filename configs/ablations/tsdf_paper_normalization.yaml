# Eq. 4d as the paper writes it (divide by the clamped weight).
base: tsdf_semantic_full.yaml
set:
  - integrator.normalization=paper
