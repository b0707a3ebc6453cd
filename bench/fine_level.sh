#!/usr/bin/env bash
# Class-adaptive resolution (configs/ablations/fine_level.yaml) on three simulated halls
# (seeds 71-73, 20 s each, model-like masks, lio odometry): simulates what is missing, then
# runs the ablation into build/bench/fine_ablation (results.md; per-class completeness in
# each run's eval JSON).
set -euo pipefail
cd "$(dirname "$0")/.."
for seed in 71 72 73; do
  rec=build/bench/fine/seed$seed
  [ -f "$rec/gt_observed.ply" ] || build/bin/semesh sim --scene hall --duration 20 --seed "$seed" --out "$rec"
done
build/bin/semesh ablate configs/ablations/fine_level.yaml --out build/bench/fine_ablation --jobs "${JOBS:-1}"
