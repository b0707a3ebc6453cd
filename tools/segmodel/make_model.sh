#!/usr/bin/env bash
# Rebuilds the shipped stand-in segmentation model, models/sim_hall_segmenter.onnx, from
# scratch: simulates the training and held-out halls, trains, exports, evaluates.
#   tools/segmodel/make_model.sh [BUILD_DIR] [WORK_DIR]
# Needs the semesh build (for `semesh sim`) and Debian's python3-torch, python3-opencv and
# python3-numpy (`scripts/deps.sh --training` installs them). About 20 minutes on 2 cores.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${1:-$root/build}"
work="${2:-$build/segmodel}"
semesh="$build/bin/semesh"
[ -x "$semesh" ] || { echo "make_model.sh: no $semesh (build semesh first: scripts/build.sh)" >&2; exit 1; }
# Debian's interpreter: torch comes from python3-torch, not from a user's virtualenv.
python=/usr/bin/python3
train_seeds=(11 12 13 14 17 18 19 20)   # each seed is another hall (bays, rows, windows)
heldout_seeds=(15 16)                   # never seen in training; the demo hall is seed 1
mkdir -p "$work"
for s in "${train_seeds[@]}" "${heldout_seeds[@]}"; do
  [ -f "$work/seed$s/recording.json" ] && continue
  # Two cameras (the second turned 90 degrees) so that the side of the hall is seen too:
  # the gallery, its stairs and the windows, which a forward camera seldom frames.
  "$semesh" sim --seed "$s" --duration 12 --cameras 2 --write-images --gt-density 1 --out "$work/seed$s" > "$work/sim$s.log"
done
train=(); for s in "${train_seeds[@]}"; do train+=("$work/seed$s"); done
heldout=(); for s in "${heldout_seeds[@]}"; do heldout+=("$work/seed$s"); done
"$python" "$here/train.py" --train "${train[@]}" --heldout "${heldout[@]}" --seed 7 --epochs 20 \
  --out "$root/models/sim_hall_segmenter.onnx"
