#!/usr/bin/env bash
# Memory over a long run: a 30-minute simulated walk that laps the same hall again and
# again (16 x 1024 LiDAR, no cameras, ground-truth poses), integrated, scored and meshed.
# Prints resident memory and map blocks every 2 minutes of recording from report.json's
# memory_over_time: after the first lap both should stay flat.
# Usage: bench/long_run.sh [MINUTES]   (default 30)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/bin/semesh"
minutes="${1:-30}"
work="$root/build/bench/long_$minutes"
mkdir -p "$work"
if [ ! -f "$work/rec/recording.bag" ]; then
  "$bin" sim --duration $((minutes * 60)) --seed 5 --beams 16 --cameras 0 --gt-density 50 --out "$work/rec" > "$work/sim.log"
fi
cat > "$work/long.yaml" <<YAML
name: long_run
calibration: {lidar_imu: $work/rec/lidar_imu.yaml}
source: {plugin: rosbag, path: $work/rec/recording.bag, topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: []}}
odometry: {plugin: trajectory_file, path: $work/rec/gt_trajectory.tum}
map: {voxel_size: 0.1}
integrator: {plugin: semantic_tsdf}
uncertainty: {plugin: uncertainty}
mesher: {plugin: marching_cubes}
exporters: [{plugin: ply}]
YAML
/usr/bin/time -v "$bin" run "$work/long.yaml" --out "$work/out" --quiet --no-progress 2> "$work/time.log" > /dev/null
/usr/bin/python3 - "$work/out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print("recording %.0f s, %d scans, wall %.0f s, peak RSS %.0f MiB" % (r["recording_seconds"], r["scans"], r["wall_seconds"], r["peak_rss_bytes"] / 2**20))
print("| recording time | scans | RSS (MiB) | peak RSS (MiB) | map blocks |")
print("|---|---|---|---|---|")
for m in r["memory_over_time"]:
    t = m["recording_s"]
    if t < 0 or int(t) % 120 < 10:
        print("| %s | %d | %.0f | %.0f | %d |" % ("end" if t < 0 else "%.0f s" % t, m["scans"], m["rss_mib"], m["peak_rss_mib"], m["map_blocks"]))
PY
