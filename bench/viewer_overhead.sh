#!/usr/bin/env bash
# The live viewer's cost to the pipeline: the demo pipeline on the demo recording, three
# runs without and three with a vtk_viewer observer (defaults, hold off, a screenshot at
# the end), all under one Xvfb (software OpenGL: the renderer competes for the same two
# cores). Prints per run the wall time and the summed time of the per-scan stages.
# Needs build/demo/recording (./scripts/demo.sh makes it).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/bin/semesh"
work="$root/build/bench/viewer"
mkdir -p "$work"
sed "s|\.\./build|$root/build|g" "$root/configs/demo.yaml" > "$work/plain.yaml"
{ cat "$work/plain.yaml"; printf 'observers:\n  - {plugin: vtk_viewer, hold: false, screenshot_at_end: last.png}\n'; } > "$work/view.yaml"
summary() {
  /usr/bin/python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s = r["stage_seconds"]
per_scan = sum(v for k, v in s.items() if k in ("odometry", "transfer", "filters.prepare", "integrator", "uncertainty", "mesher", "observers"))
extra = ""
if "viewer.frames_rendered" in r:
    extra = ", frames %d, window start %.2f s, final view %.2f s" % (r["viewer.frames_rendered"], r["viewer.start_seconds"], r["viewer.finish_seconds"])
print("wall %.2f s, per-scan stages %.2f s (observers %.2f s)%s" % (r["wall_seconds"], per_scan, s.get("observers", 0.0), extra))
PY
}
one() {
  "$bin" run "$work/$1.yaml" --out "$work/out_$1_$2" --quiet --no-progress > /dev/null
  printf '%-6s run %d: ' "$1" "$2"
  summary "$work/out_$1_$2/report.json"
}
if [ -z "${DISPLAY:-}" ]; then
  exec xvfb-run -a -s "-screen 0 1600x1200x24" bash "$0" "$@"
fi
# Interleaved, so that drifts of a shared machine hit both alike.
for i in $(seq 1 "${RUNS:-3}"); do
  one plain "$i"
  one view "$i"
done
