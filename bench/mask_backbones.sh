#!/usr/bin/env bash
# The demo with three mask backbones, end to end, on the demo recording (seed 1, 20 s):
#   gt     coco_panoptic on the simulator's exact masks (masks_gt)
#   sim    coco_panoptic on the simulator's imperfect masks (the demo as shipped)
#   model  onnx_segmenter running the shipped stand-in model on every frame
# Prints mesh accuracy / completeness / F1 and mesh-label accuracy, point-label precision
# and coverage, wall time, per-scan time and the model's time per frame.
# Usage: bench/mask_backbones.sh [OUT_DIR]   (after ./scripts/demo.sh made the recording)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/bench/mask_backbones}
semesh=build/bin/semesh
rec=build/demo/recording
[ -f "$rec/recording.json" ] || { echo "no $rec: run ./scripts/demo.sh first" >&2; exit 1; }
mkdir -p "$out"
declare -A configs=([gt]=configs/demo.yaml [sim]=configs/demo.yaml [model]=configs/demo_live_model.yaml)
declare -A extra=([gt]="--set masks.path=$rec/masks_gt" [sim]="" [model]="")
printf "%-6s %8s %8s %8s %8s %9s %9s %9s %8s %9s %9s\n" masks acc_cm comp_cm F1@10 mesh_lab pt_prec pt_cover wall_s scan_ms model_ms net_ms
for v in gt sim model; do
  run="$out/$v"
  rm -rf "$run"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  $semesh run "${configs[$v]}" --quiet --no-progress --out "$run" ${extra[$v]} > "$run.log" 2>&1
  end=$(date +%s.%N)
  # The mesh goes into the ground truth's frame by the alignment that uses the orientations too.
  $semesh eval traj --est "$run/trajectory.tum" --gt "$rec/gt_trajectory.tum" --align poses --json "$run/traj.json" > /dev/null
  $semesh eval labels --labelled "$run/labelled" --gt "$rec/gt_labels" --json "$run/labels.json" > /dev/null
  $semesh eval mesh --mesh "$run/mesh.ply" --gt "$rec/gt_points.ply" --align "$run/traj.json" --samples 200000 \
    --json "$run/mesh_eval.json" > /dev/null
  /usr/bin/python3 - "$run" "$v" "$start" "$end" <<'PY'
import json, sys
run, name, start, end = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
m = json.load(open(f"{run}/mesh_eval.json")); l = json.load(open(f"{run}/labels.json")); r = json.load(open(f"{run}/report.json"))
t = {round(x["tau_m"], 3): x for x in m["thresholds"]}[0.1]
scan = sum(v["median_ms"] for k, v in r["stage_ms_per_scan"].items())
mm = r.get("sections", {}).get("mask_model", {})
print("%-6s %8.2f %8.2f %8.2f %8.2f %9.2f %9.2f %9.1f %8.1f %9s %9s" % (
    name, 100 * m["at_tau"]["acc_rmse_m"], 100 * m["at_tau"]["comp_rmse_m"], t["f1_percent"],
    m["label_accuracy_percent"], 100 * l["precision"], 100 * l["coverage"], end - start, scan,
    "%.1f" % mm["ms_per_frame"] if mm else "-", "%.1f" % mm["inference_ms_per_frame"] if mm else "-"))
PY
done
