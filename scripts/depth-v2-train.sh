#!/usr/bin/env bash
# Depth network v2 (issue 16, models/MODEL_CARD.md): the shipped v1 weights given an
# occlusion-boundary head and trained on generator 3's photoreal scenes with the structure
# losses at the v1 resolution (256x128), in two stages; optionally a third at 512x256.
#   data:  240 training scenes (the train preset's seeds; capture and +0.25 m views) and a
#          separate 32-scene validation set (other seeds) at 512x256, generator 3; for stage C
#          also 160 more generator-3 scenes (seed 26026) and 80 generator-2 scenes (seed 26027);
#   stage A: --init models/depth_net.pt --boundary, 240 scenes, batch 4, lr 2e-4 -> 1e-5;
#   stage C: --init stage A's best, all 480 scenes, batch 4, lr 1e-4 -> 1e-5 (the shipped weights);
#   stage D (only with STEPS_D > 0): --init stage C, those 480 and 320 more generator-3 scenes
#          (seed 36036), 800 in all, batch 4, lr 5e-5 -> 1e-5;
#   stage B (only with STEPS_B > 0): --init stage A's best at 512x256, batch 2, lr 1e-4 -> 1e-5.
# Weights are selected on the validation set only (never on ../shared/data).
# Usage: scripts/depth-v2-train.sh DIR [EYELEVEL]
# Environment: STEPS_A (default 1800), STEPS_C (default 4000), STEPS_D and STEPS_B (default 0:
# skipped),
# TRAIN_SCENES (240), VAL_SCENES (32).
# Every step is skipped when its output exists, so an interrupted run resumes (a training stage
# resumes from its checkpoint).
set -euo pipefail
dir=${1:?usage: $0 DIR [EYELEVEL]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=$(realpath "${2:-$repo/build/src/eyelevel/tools/eyelevel}")
steps_a=${STEPS_A:-1800}
steps_c=${STEPS_C:-4000}
steps_b=${STEPS_B:-0}
steps_d=${STEPS_D:-0}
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
synth extra3 --family mixed --count 160 --seed 26026 --size 512x256 --shifts 0.25
synth extra2 --generator 2 --family mixed --count 80 --seed 26027 --size 512x256 --shifts 0.25
link() {  # link FOLDER SETS...: every scene of the sets, linked under one folder
  mkdir -p "$1"
  local set scene
  for set in "${@:2}"; do
    for scene in "$set"/*/; do
      scene=${scene%/}
      ln -sfn "../$scene" "$1/${set}_$(basename "$scene")"
    done
  done
}
link train_c train extra2 extra3
if (( steps_d > 0 )); then
  synth extra4 --family mixed --count 320 --seed 36036 --size 512x256 --shifts 0.25
  link train_d train extra2 extra3 extra4
fi

losses=(--boundary --silog-weight 1 --gradient-weight 0.5 --boundary-weight 1 --max-tilt-deg 3
  --max-noise 0.02)
train() {  # train NAME DATA INIT HEIGHT BATCH STEPS LR SEED
  local name=$1 data=$2 init=$3 height=$4 batch=$5 steps=$6 lr=$7 seed=$8
  [[ -f "$name.done" ]] && return
  local start=(--init "$init")
  [[ -f "work_$name/state.txt" ]] && start=(--resume)
  nice -n 5 "$eyelevel" train depth --data "$data" --val-data val --height "$height" \
    --batch "$batch" --steps "$steps" --lr "$lr" --lr-min 1e-5 --val-every "${VAL_EVERY:-200}" \
    --val-views 64 --warmup-steps 100 --seed "$seed" "${losses[@]}" "${start[@]}" -o "$name.pt" \
    --work-dir "work_$name"
  touch "$name.done"
}
train stage_a train "$repo/models/depth_net.pt" 128 4 "$steps_a" 2e-4 16
VAL_EVERY=250 train stage_c train_c stage_a.pt 128 4 "$steps_c" 1e-4 17
if (( steps_d > 0 )); then
  VAL_EVERY=250 train stage_d train_d stage_c.pt 128 4 "$steps_d" 5e-5 18
fi
if (( steps_b > 0 )); then
  train stage_b train stage_a.pt 256 2 "$steps_b" 1e-4 16
fi
echo "v2 weights: $dir/stage_c.pt (curves: work_stage_a/val.csv, work_stage_c/val.csv)"
