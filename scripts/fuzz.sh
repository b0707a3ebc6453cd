#!/usr/bin/env bash
# Fuzzes every parser of outside input with libFuzzer for a bounded time:
#   ./scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s, all targets)
# Targets: pipeline_yaml calibration pointcloud2 coco_panoptic ply pcd map
# (fuzz/fuzz_targets.hpp). Builds them with clang + ASan + UBSan in build_fuzz/, makes the
# seed corpus from the simulator with the regular build, runs each target, and lists the
# inputs that crashed under build/fuzz/findings/<target>/. A finding, once fixed, goes to
# tests/fuzz_regressions/<target>/, which the test suite replays.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(pipeline_yaml calibration pointcloud2 coco_panoptic ply pcd map)
jobs="$(nproc 2>/dev/null || echo 2)"
command -v clang++ > /dev/null || { echo "fuzz.sh: clang++ is missing (apt-get install clang libclang-rt-14-dev)"; exit 2; }

# The seed corpus comes from the regular build's simulator.
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$root/build" -j "$jobs" --target semesh_fuzz_seeds_tool
work="$root/build/fuzz"
rm -rf "$work/seeds"
"$root/build/bin/semesh_fuzz_seeds" "$work/seeds" "$root"

CC=clang CXX=clang++ cmake -S "$root" -B "$root/build_fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEMESH_FUZZ=ON \
  -DSEMESH_BUILD_TESTS=OFF > /dev/null
cmake --build "$root/build_fuzz" -j "$jobs" --target fuzz_all

export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"  # third-party caches are not findings
status=0
for t in "${targets[@]}"; do
  corpus="$work/corpus/$t"
  findings="$work/findings/$t"
  mkdir -p "$corpus" "$findings"
  cp -n "$work/seeds/$t/"* "$corpus/" 2> /dev/null || true
  [ -d "$root/tests/fuzz_regressions/$t" ] && cp -n "$root/tests/fuzz_regressions/$t/"* "$corpus/" 2> /dev/null || true
  echo "== $t: $seconds s"
  if ! "$root/build_fuzz/bin/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=20 -max_len=262144 \
      -artifact_prefix="$findings/" "$corpus" > "$work/$t.log" 2>&1; then
    status=1
  fi
  tail -n 2 "$work/$t.log" | sed 's/^/   /'
  n=$(find "$findings" -type f | wc -l)
  [ "$n" -eq 0 ] || { echo "   $n finding(s) in $findings"; status=1; }
done
[ "$status" -eq 0 ] && echo "fuzz.sh: no findings" || echo "fuzz.sh: findings above; fix them and keep each input in tests/fuzz_regressions/<target>/"
exit "$status"
