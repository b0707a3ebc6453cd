#!/usr/bin/env bash
# The integrator ablation on three simulated halls (seeds 1-3, DURATION seconds each,
# 32 beams, model-like masks, ground-truth poses): simulates what is missing, then runs
# configs/ablations/paper_table1_seeds.yaml into build/bench/table1_seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${DURATION:-30}
for seed in 1 2 3; do
  rec=build/bench/seed$seed
  [ -f "$rec/recording.json" ] || build/bin/semesh sim --scene hall --duration "$duration" --seed "$seed" --beams 32 --out "$rec"
done
build/bin/semesh ablate configs/ablations/paper_table1_seeds.yaml --out build/bench/table1_seeds --jobs "${JOBS:-1}"
