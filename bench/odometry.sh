#!/usr/bin/env bash
# The odometry benchmark of docs/benchmarks.md: three 60 s simulated walks (32 beams,
# 16 beams, fast head turns up to ~180 deg/s), each odometry (lio; lidar_odometry with its
# own point-to-plane and with PCL's GICP, IMU unused) pinned to one core, ATE / RPE against
# the ground truth. Usage: bench/odometry.sh [OUT_DIR]   (default build/bench/odometry)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/bench/odometry}
semesh=build/bin/semesh
mkdir -p "$out"
declare -A sims=(
  [walk32]="--beams 32 --speed 1.2"
  [walk16]="--beams 16 --speed 1.2"
  [turns32]="--beams 32 --speed 1.2 --sway-deg 60 --sway-freq 0.48"
)
printf "%-8s %-16s %10s %10s %8s %10s %10s %10s %10s\n" recording odometry "median_ms" "p95_ms" "RTF" "ATE_m" "drift_%" "RPE1m_%" "RPE10m_%"
for name in walk32 walk16 turns32; do
  rec="$out/$name"
  if [ ! -f "$rec/recording.json" ]; then
    # shellcheck disable=SC2086
    $semesh sim --scene hall --duration 60 --seed 11 --cameras 0 --gt-density 0 ${sims[$name]} --out "$rec" > "$rec.sim.log"
  fi
  for odo in lio lidar_odometry gicp; do
    case $odo in
      lio) config=configs/lio_sim.yaml; extra=() ;;
      lidar_odometry) config=configs/lidar_odometry_sim.yaml; extra=() ;;
      gicp) config=configs/lidar_odometry_sim.yaml; extra=(--set odometry.registration=gicp) ;;
    esac
    run="$rec/run_$odo"
    taskset -c 0 $semesh run $config --quiet --no-progress --out "$run" "${extra[@]}" \
      --set source.path="$rec/recording.bag" --set calibration.lidar_imu="$rec/lidar_imu.yaml" > "$run.log"
    $semesh eval traj --est "$run/trajectory.tum" --gt "$rec/gt_trajectory.tum" --json "$run/traj.json" > "$run.eval.log"
    python3 - "$run" "$name" "$odo" <<'PY'
import json, sys
run, name, odo = sys.argv[1], sys.argv[2], sys.argv[3]
r = json.load(open(run + "/report.json")); t = json.load(open(run + "/traj.json"))
o = r["stage_ms_per_scan"]["odometry"]
rpe = {s["segment_m"]: s for s in t["rpe"]}
print("%-8s %-16s %10.2f %10.2f %8.1f %10.4f %10.3f %10.3f %10.3f" % (name, odo, o["median_ms"], o["p95_ms"], 100.0 / o["median_ms"],
      t["ate_rmse_m"], t["final_drift_percent"], rpe[1.0]["trans_mean_percent"], rpe[10.0]["trans_mean_percent"]))
PY
  done
done
