# No sparsity compensation inside the band (eq. 4b, gamma = 1).
base: tsdf_semantic_full.yaml
set:
  - integrator.sparsity_gamma=1
