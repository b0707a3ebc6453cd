# The paper's class rules instead of semesh's: walls and floors x 1.2, railings x 0.5,
# the drop-off for every class, f_range 1 / 1.2 / 1.5 (docs/label_aware_tsdf.md).
base: tsdf_semantic_full.yaml
set:
  - classes=../classes/paper_multipliers.yaml
  - integrator.range_multipliers=[1,1.2,1.5]
