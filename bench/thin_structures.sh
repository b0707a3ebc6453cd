#!/usr/bin/env bash
# The thin-structure label rules' ablation (configs/ablations/thin_structures.yaml) on three
# simulated halls (seeds 51-53, 20 s each, model-like masks, lio odometry): simulates what is
# missing, then runs it into build/bench/thin_ablation (results.md: geometry, then labels).
set -euo pipefail
cd "$(dirname "$0")/.."
for seed in 51 52 53; do
  rec=build/bench/thin/seed$seed
  [ -f "$rec/recording.json" ] || build/bin/semesh sim --scene hall --duration 20 --seed "$seed" --out "$rec"
done
build/bin/semesh ablate configs/ablations/thin_structures.yaml --out build/bench/thin_ablation --jobs "${JOBS:-1}"
