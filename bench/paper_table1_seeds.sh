#!/usr/bin/env bash
# The integrator ablation on three simulated halls (seeds 2-4, DURATION seconds each,
# default 60, 32 beams, model-like masks, ground-truth poses): simulates what is missing
# (or was simulated for another duration), then runs
# configs/ablations/paper_table1_seeds.yaml into build/bench/table1_seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${DURATION:-60}
for seed in 2 3 4; do
  rec=build/bench/table1/seed$seed
  if ! grep -q "\"duration_s\": $duration.0," "$rec/recording.json" 2>/dev/null; then
    rm -rf "$rec"
    build/bin/semesh sim --scene hall --duration "$duration" --seed "$seed" --beams 32 --out "$rec"
  fi
done
build/bin/semesh ablate configs/ablations/paper_table1_seeds.yaml --out build/bench/table1_seeds --jobs "${JOBS:-1}"
# The same halls with the pipeline's own odometry (lio) instead of ground-truth poses.
build/bin/semesh ablate configs/ablations/paper_table1_seeds_lio.yaml --out build/bench/table1_seeds_lio --jobs "${JOBS:-1}"
