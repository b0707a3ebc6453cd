#!/usr/bin/env bash
# The label-transfer ablation of docs/benchmarks.md: model-like masks, a camera 30 ms
# after the LiDAR (the simulator's default phase), ground-truth poses; no filters, each
# filter alone, all filters, with and without motion correction; the same on a recording
# with fast head turns. Usage: bench/label_transfer.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/bench/label_transfer}
semesh=build/bin/semesh
mkdir -p "$out"
declare -A sims=([walk]="--speed 1.2" [turns]="--speed 1.2 --sway-deg 60 --sway-freq 0.48")
declare -A variants=(
  [none]=""
  [erosion]="--set filters.0.enabled=true"
  [boundary]="--set filters.1.enabled=true"
  [depth]="--set filters.2.enabled=true"
  [all]="--set filters.0.enabled=true --set filters.1.enabled=true --set filters.2.enabled=true"
)
printf "%-6s %-9s %-7s %10s %10s\n" rec filters motion precision coverage
for rec_name in walk turns; do
  rec="$out/$rec_name"
  if [ ! -f "$rec/recording.json" ]; then
    # shellcheck disable=SC2086
    $semesh sim --scene hall --duration 20 --seed 21 --gt-density 0 ${sims[$rec_name]} --out "$rec" > "$rec.sim.log"
  fi
  for v in none erosion boundary depth all; do
    for mc in true false; do
      run="$rec/run_${v}_${mc}"
      rm -rf "$run"
      # shellcheck disable=SC2086
      $semesh run configs/ablations/label_transfer.yaml --quiet --no-progress --out "$run" \
        --set source.path="$rec/recording.bag" --set masks.path="$rec/masks" --set odometry.path="$rec/gt_trajectory.tum" \
        --set calibration.camchain="$rec/camchain.yaml" --set calibration.lidar_imu="$rec/lidar_imu.yaml" \
        --set transfer.motion_correction=$mc ${variants[$v]} > "$run.log"
      $semesh eval labels --labelled "$run/labelled" --gt "$rec/gt_labels" --json "$run/labels.json" > /dev/null
      python3 -c "import json,sys; j=json.load(open('$run/labels.json')); print('%-6s %-9s %-7s %9.2f%% %9.2f%%' % ('$rec_name','$v','$mc',100*j['precision'],100*j['coverage']))"
    done
  done
done
