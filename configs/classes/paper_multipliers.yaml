# The label-aware TSDF's class rules as the paper gives them: railings tighter (x 0.5),
# walls and floors wider (x 1.2), every class with the behind-surface drop-off (eq. 4a).
# semesh's built-in table differs (docs/label_aware_tsdf.md); this file is for comparing
# the two: `--set classes=configs/classes/paper_multipliers.yaml` together with
# `--set integrator.range_multipliers=[1,1.2,1.5]` runs the paper's eq. 3 as written.
base: ade20k
classes:
  - {id: 0, name: wall, truncation: 1.2}
  - {id: 3, name: floor, truncation: 1.2, drop_off: true}
  - {id: 5, name: ceiling, drop_off: true}
  - {id: 38, name: railing, truncation: 0.5}
  - {id: 95, name: bannister, truncation: 0.5}
  - {id: 42, name: column, truncation: 1.0}
  - {id: 53, name: stairs, truncation: 1.0}
  - {id: 59, name: stairway, truncation: 1.0}
  - {id: 121, name: step, truncation: 1.0}
  - {id: 69, name: bench, truncation: 1.0}
