# No segment-to-instance assignment (voxels carry no map instance).
base: tsdf_semantic_full.yaml
set:
  - integrator.instances=false
