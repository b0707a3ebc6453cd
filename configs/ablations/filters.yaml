# Label-transfer filters as an ablation grid (label_transfer.yaml has every filter off):
# each filter alone, all three, and none; the meshes' label accuracy and geometry.
#   build/bin/semesh ablate configs/ablations/filters.yaml --out out/filters
base: label_transfer.yaml
recordings:
  - name: demo_hall
    set: [integrator.plugin=semantic_tsdf, mesher.plugin=marching_cubes]
    gt: ../../build/demo/recording/gt_points.ply
variants:
  - {name: no_filters, set: []}
  - {name: mask_erosion, set: [filters.mask_erosion.enabled=true]}
  - {name: boundary_distance, set: [filters.boundary_distance.enabled=true]}
  - {name: depth_discontinuity, set: [filters.depth_discontinuity.enabled=true]}
  - {name: all_filters, set: [filters.mask_erosion.enabled=true, filters.boundary_distance.enabled=true, filters.depth_discontinuity.enabled=true]}
eval: {samples: 300000, dmax: 1.0, tau: 0.30, thresholds: [0.05, 0.10, 0.30], observed_voxel: 0.2}
