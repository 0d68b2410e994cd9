#!/usr/bin/env bash
# The worth of generator 3's data, measured by transfer (issue 15, models/MODEL_CARD.md): the
# shipped depth-network architecture trained from scratch with one and the same budget (1000
# steps, batch 4, 256x128, lr 3e-4 -> 1e-5 cosine, seed 1) on 240 scenes of generator 2 (old/)
# and on 240 scenes of generator 3 (new/), capture + 0.25 m views at 512x256; then both scored on
# ../shared/data/real-depth (scripts/real-depth-report.sh, every validation checkpoint: the
# curves) and on reduced benches of both generators (eval --depth estimated).
# Usage: scripts/transfer-experiment.sh DIR [EYELEVEL]   (about 75 min on 2 cores)
# Every step is skipped when its output exists, so an interrupted run resumes.
set -euo pipefail
dir=${1:?usage: $0 DIR [EYELEVEL]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=$(realpath "${2:-$repo/build/src/eyelevel/tools/eyelevel}")
mkdir -p "$dir"
cd "$dir"

synth() {  # synth NAME SYNTH-OPTIONS...
  if [[ ! -f "$1/.complete" ]]; then
    nice -n 5 "$eyelevel" synth "${@:2}" -o "$1"
    touch "$1/.complete"
  fi
}
synth old --generator 2 --family mixed --count 240 --seed 9000 --size 512x256 --shifts 0.25
synth new --family mixed --count 240 --seed 9000 --size 512x256 --shifts 0.25
synth bench3 --preset bench --count 4 --size 512x256
synth bench2 --generator 2 --preset bench --count 3 --size 512x256

# Training, keeping every validation checkpoint (checkpoint.pt is overwritten at each).
train() {  # train NAME
  [[ -f "train_$1.pt" ]] && return
  (
    last=""
    while sleep 10; do
      if [[ -f "work_$1/checkpoint.pt" ]]; then
        m=$(stat -c %Y "work_$1/checkpoint.pt")
        if [[ "$m" != "$last" ]]; then
          sleep 5
          cp "work_$1/checkpoint.pt" "work_$1/snap_$(wc -l <"work_$1/val.csv").pt"
          last=$m
        fi
      fi
    done
  ) &
  local snapper=$!
  nice -n 5 "$eyelevel" train depth --data "$1" --steps 1000 --batch 4 --lr 3e-4 --lr-min 1e-5 \
    --val-every 250 --val-views 40 --seed 1 --branches both -o "train_$1.pt" --work-dir "work_$1"
  sleep 15
  kill "$snapper"
}
train old
train new

# Scores: real-depth curves (snap_N.pt = the checkpoint of validation N - 1, step 250 (N - 2)),
# and the reduced benches with the final weights.
for which in old new; do
  for snap in "work_$which"/snap_*.pt; do
    name=$(basename "$snap" .pt)
    [[ -f "real_$which/$name/report.md" ]] ||
      EYELEVEL=$eyelevel "$repo/scripts/real-depth-report.sh" "$snap" "real_$which/$name" >/dev/null
  done
  for bench in bench2 bench3; do
    [[ -f "eval_${which}_$bench/report.md" ]] ||
      "$eyelevel" eval "$bench" --depth estimated --depth-weights "train_$which.pt" \
        --methods identity --shift-m 0.25 -o "eval_${which}_$bench"
  done
done
echo "transfer experiment: results under $dir (real_*/snap_*/report.md, eval_*/report.md)"
