# The geometry-only baseline (Voxblox-like): fixed truncation mu0, no label state.
base: tsdf_semantic_full.yaml
set:
  - integrator.semantics=false
