#!/usr/bin/env bash
# The instance layer's ablation (configs/ablations/instances.yaml) on three simulated halls
# (seeds 91-93, 20 s each, model-like masks, lio odometry): simulates what is missing, then
# runs it into build/bench/instances_ablation (results.md: geometry, then panoptic quality).
set -euo pipefail
cd "$(dirname "$0")/.."
for seed in 91 92 93; do
  rec=build/bench/instances/seed$seed
  [ -f "$rec/recording.json" ] || build/bin/semesh sim --scene hall --duration 20 --seed "$seed" --out "$rec"
done
build/bin/semesh ablate configs/ablations/instances.yaml --out build/bench/instances_ablation --jobs "${JOBS:-1}"
