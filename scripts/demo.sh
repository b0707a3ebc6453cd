#!/usr/bin/env bash
# The first command for a new user: installs the Debian packages, builds semesh, simulates
# a 20 s recording of a hall and runs the demo pipeline on it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
rec=build/demo/recording
out=build/demo/out
if [ ! -f "$rec/recording.json" ]; then
  build/bin/semesh sim --scene hall --duration 20 --seed 1 --out "$rec"
fi
build/bin/semesh run configs/demo.yaml --out "$out"
build/bin/semesh eval traj --est "$out/trajectory.tum" --gt "$rec/gt_trajectory.tum" --json "$out/trajectory_eval.json"
build/bin/semesh eval labels --labelled "$out/labelled" --gt "$rec/gt_labels" --json "$out/labels_eval.json"
# The labels the finished mesh gives the same points (the map fused every view of them).
build/bin/semesh eval labels --labelled "$out/labelled" --gt "$rec/gt_labels" --map "$out/mesh.ply" --trajectory "$out/trajectory.tum" \
  --lidar-imu "$rec/lidar_imu.yaml" --json "$out/labels_map_eval.json" > /dev/null
# The mesh against the ground truth's triangles (no floor from a sampling density), carried
# into its frame by the trajectory alignment that uses the orientations too (the ATE's,
# by positions only, leaves the roll about a nearly straight path free).
build/bin/semesh eval traj --est "$out/trajectory.tum" --gt "$rec/gt_trajectory.tum" --align poses --json "$out/map_alignment.json" > /dev/null
build/bin/semesh eval mesh --mesh "$out/mesh.ply" --gt "$rec/gt_mesh.ply" --distance surface --align "$out/map_alignment.json" \
  --samples 200000 --json "$out/mesh_eval.json" --md "$out/mesh_eval.md"
echo
echo "demo done: results in $out: mesh.ply, mesh.usda (+ mesh_eval.json / .md), report.json,"
echo "  trajectory.tum (+ trajectory_eval.json, map_alignment.json), labelled/ (+ labels_eval.json, labels_map_eval.json)"
