#!/usr/bin/env bash
# Depth network v2 (issue 16, models/MODEL_CARD.md): the shipped v1 weights given an
# occlusion-boundary head and trained on generator 3's photoreal scenes with the structure
# losses, first at the v1 resolution (256x128), then at 512x256.
#   data:  240 training scenes (the train preset's seeds; capture and +0.25 m views) and a
#          separate 32-scene validation set (other seeds) at 512x256, generator 3;
#   stage A: --init models/depth_net.pt --boundary, 256x128, batch 4, lr 2e-4 -> 1e-5;
#   stage B: --init stage A's best, 512x256, batch 2, lr 1e-4 -> 1e-5.
# Weights are selected on the validation set only (never on ../shared/data).
# Usage: scripts/depth-v2-train.sh DIR [EYELEVEL]
# Environment: STEPS_A (default 1800), STEPS_B (default 600), TRAIN_SCENES (240), VAL_SCENES (32).
# Every step is skipped when its output exists, so an interrupted run resumes (a training stage
# resumes from its checkpoint).
set -euo pipefail
dir=${1:?usage: $0 DIR [EYELEVEL]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=$(realpath "${2:-$repo/build/src/eyelevel/tools/eyelevel}")
steps_a=${STEPS_A:-1800}
steps_b=${STEPS_B:-600}
mkdir -p "$dir"
cd "$dir"

synth() {  # synth NAME SYNTH-OPTIONS...
  if [[ ! -f "$1/.complete" ]]; then
    rm -rf "$1"
    nice -n 5 "$eyelevel" synth "${@:2}" -o "$1"
    touch "$1/.complete"
  fi
}
synth train --preset train --count "${TRAIN_SCENES:-240}" --size 512x256 --shifts 0.25
synth val --family mixed --count "${VAL_SCENES:-32}" --seed 16016 --size 512x256 --shifts 0.25

losses=(--boundary --silog-weight 1 --gradient-weight 0.5 --boundary-weight 1 --max-tilt-deg 3
  --max-noise 0.02)
train() {  # train NAME INIT HEIGHT BATCH STEPS LR
  local name=$1 init=$2 height=$3 batch=$4 steps=$5 lr=$6
  [[ -f "$name.done" ]] && return
  local start=(--init "$init")
  [[ -f "work_$name/state.txt" ]] && start=(--resume)
  nice -n 5 "$eyelevel" train depth --data train --val-data val --height "$height" \
    --batch "$batch" --steps "$steps" --lr "$lr" --lr-min 1e-5 --val-every 200 --val-views 64 \
    --warmup-steps 100 --seed 16 "${losses[@]}" "${start[@]}" -o "$name.pt" --work-dir "work_$name"
  touch "$name.done"
}
train stage_a "$repo/models/depth_net.pt" 128 4 "$steps_a" 2e-4
train stage_b stage_a.pt 256 2 "$steps_b" 1e-4
echo "v2 weights: $dir/stage_b.pt (curves: work_stage_a/val.csv, work_stage_b/val.csv)"
