#!/usr/bin/env bash
# The README's install section, as a user follows it: install into a temporary prefix,
# list the plugins from there, simulate a short recording with the installed binary and
# run the installed demo configs on it (masks from disk, and the shipped ONNX model); then
# the installed Python package, with the interpreter it was built for ($2).
set -euo pipefail
build_dir=$1
python=${2:-/usr/bin/python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"

cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"
semesh="$prefix/bin/semesh"
share="$prefix/share/semesh"
unset SEMESH_PLUGIN_PATH  # only what the install holds

listing=$("$semesh" plugins)
grep -q "$prefix/lib/semesh/plugins" <<< "$listing" || { echo "plugins not found in the prefix:"; echo "$listing"; exit 1; }
for p in rosbag lio lidar_odometry coco_panoptic onnx_segmenter semantic_tsdf marching_cubes ply usd; do
  grep -q "^  $p - " <<< "$listing" || { echo "the installed semesh does not list $p"; exit 1; }
done
[ -f "$share/models/sim_hall_segmenter.onnx" ] || { echo "models/ is not installed beside configs/"; exit 1; }

cd "$work"  # a user's own folder: relative paths below are theirs
"$semesh" sim --duration 3 --beams 16 --columns 256 --out rec > sim.log
"$semesh" validate "$share/configs/demo.yaml" --set vars.recording=rec
"$semesh" run "$share/configs/demo.yaml" --set vars.recording=rec --out out --quiet
[ -s out/mesh.ply ] || { echo "the installed demo config wrote no mesh"; exit 1; }
"$semesh" run "$share/configs/demo_live_model.yaml" --set vars.recording=rec --out out_live --quiet
[ -s out_live/mesh.ply ] || { echo "the installed live-model config wrote no mesh"; exit 1; }

# The Python package in the prefix's dist-packages, its plugins the prefix's.
package=$(find "$prefix" -path "*/dist-packages/semesh/__init__.py")
[ -n "$package" ] || { echo "the Python package is not installed under $prefix/lib/python3.*/dist-packages"; exit 1; }
PYTHONPATH=$(dirname "$(dirname "$package")") "$python" - "$prefix" "$share" <<'PY'
import sys
import semesh
prefix, share = sys.argv[1], sys.argv[2]
assert semesh.__file__.startswith(prefix), semesh.__file__
files = {p["file"] for p in semesh.plugins()}
assert files and all(f.startswith(prefix) for f in files), files
r = semesh.run(f"{share}/configs/demo.yaml", set={"vars.recording": "rec"}, keep_map=False)
assert len(r.mesh.faces) > 1000, r
print(f"installed Python package: {len(files)} plugins from the prefix, the demo config meshed ({len(r.mesh.faces)} faces)")
PY
echo "install: plugins listed from the prefix, demo and live-model configs ran from share/semesh, the Python package too"
