#!/usr/bin/env bash
# Installs the semesh build into a temporary prefix, builds examples/custom_plugin against
# it with find_package(semesh), and checks that the installed semesh lists and runs it.
set -euo pipefail
build_dir=$1
example_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$example_dir" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log"
cmake --build "$work/build" -j 2 > "$work/build.log"

export SEMESH_PLUGIN_PATH="$work/build:$build_dir/test_plugins"
listing=$("$work/prefix/bin/semesh" plugins scan_stats_csv)
echo "$listing"
grep -q "scan_stats_csv  (observer" <<< "$listing"
grep -q "file (string) = scan_stats.csv" <<< "$listing"
# The installed plugins are found from the install prefix, not the build tree.
all=$("$work/prefix/bin/semesh" plugins)
grep -q "$work/prefix/lib/semesh/plugins" <<< "$all"
grep -q "rosbag - LiDAR, IMU and camera messages" <<< "$all"

cat > "$work/p.yaml" <<'YAML'
source: {plugin: test_source, scans: 3}
odometry: {plugin: test_odometry}
observers: [{plugin: scan_stats_csv}]
YAML
"$work/prefix/bin/semesh" run "$work/p.yaml" --out "$work/out" --quiet
rows=$(wc -l < "$work/out/scan_stats.csv")
[ "$rows" -eq 4 ] || { echo "expected a header and 3 rows, got $rows lines"; exit 1; }
echo "out-of-tree plugin: built, listed and run"
