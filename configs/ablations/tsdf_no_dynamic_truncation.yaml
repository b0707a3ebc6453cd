# Labels fused, but the truncation stays mu0 (no class or range multipliers).
base: tsdf_semantic_full.yaml
set:
  - integrator.dynamic_truncation=false
