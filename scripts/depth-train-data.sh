#!/usr/bin/env bash
# Lays out the data of the shipped depth network's training stages (models/MODEL_CARD.md), made by
# generator 2 (the procedural scenes the shipped weights were trained on):
#   DIR/train-inpaint  100 scenes, seed 7000 (stage 1; also the inpainter's data)
#   DIR/train-extra    200 scenes, seed 7001
#   DIR/train-extra2   200 scenes, seed 7002
#   DIR/train-extra3   200 scenes, seed 7003
#   DIR/train-300      stage 2: train-inpaint + train-extra (symlinks; validation = the last 8)
#   DIR/train-500      stage 3: train-inpaint + train-extra 0-191 + train-extra2 + train-extra
#                      192-199, so the validation scenes (the last 8) are stage 2's.
#   DIR/train-700      stage 4: as train-500 with train-extra3 before the same 8 validation scenes.
#   DIR/tune40         40 scenes, seed 7100, capture and +0.25 m views: the validation set that
#                      chose stage 4's weights (never trained on, not the bench).
# Usage: scripts/depth-train-data.sh DIR [EYELEVEL]   (about 20 min and 4 GB on 2 cores)
set -euo pipefail
dir=${1:?usage: $0 DIR [EYELEVEL]}
eyelevel=${2:-build/src/eyelevel/tools/eyelevel}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

synth() {  # synth NAME COUNT SEED [SYNTH OPTIONS...]
  if [[ ! -f "$dir/$1/.complete" ]]; then
    "$eyelevel" synth --generator 2 --count "$2" --family mixed --seed "$3" "${@:4}" -o "$dir/$1"
    touch "$dir/$1/.complete"
  fi
}
synth train-inpaint 100 7000
synth train-extra 200 7001
synth train-extra2 200 7002
synth train-extra3 200 7003
synth tune40 40 7100 --shifts 0.25

link() {  # link TARGET SCENE_DIR...: TARGET/NNNN_family -> SCENE_DIR, numbered in order
  local target=$1 i=0 scene
  shift
  rm -rf "$target"
  mkdir -p "$target"
  for scene in "$@"; do
    local name
    name=$(basename "$scene")
    ln -s "$scene" "$target/$(printf '%04d' "$i")_${name#*_}"
    i=$((i + 1))
  done
}
mapfile -t base < <(ls -d "$dir"/train-inpaint/[0-9]*_*)
mapfile -t extra < <(ls -d "$dir"/train-extra/[0-9]*_*)
mapfile -t extra2 < <(ls -d "$dir"/train-extra2/[0-9]*_*)
mapfile -t extra3 < <(ls -d "$dir"/train-extra3/[0-9]*_*)
link "$dir/train-300" "${base[@]}" "${extra[@]}"
link "$dir/train-500" "${base[@]}" "${extra[@]:0:192}" "${extra2[@]}" "${extra[@]:192}"
link "$dir/train-700" "${base[@]}" "${extra[@]:0:192}" "${extra2[@]}" "${extra3[@]}" "${extra[@]:192}"
for stage in 300 500 700; do
  echo "$dir/train-$stage: $(ls "$dir/train-$stage" | wc -l) scenes"
done
