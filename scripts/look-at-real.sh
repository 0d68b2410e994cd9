#!/usr/bin/env bash
# Pictures of what the pipeline makes of every photograph in ../shared/data, for people to look
# at (issue 16): for each one, `eyelevel adapt` with its inspection sheet (input, depth, labels,
# occlusion boundary, depth edges, hidden layer, adapted view and its disoccluded pixels) and two
# headset views of the adapted panorama (front and back, 90 degrees).
#   real/ and real-depth/ photographs: the eye moves up 0.25 m (a 1.40 m tripod, a 1.65 m eye);
#   real-pairs/ tops: down 0.20 m, as the pairs were shot.
# Usage: scripts/look-at-real.sh OUT [EYELEVEL]   (OUT is created; existing files are kept)
set -euo pipefail
out=${1:?usage: $0 OUT [EYELEVEL]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=$(realpath "${2:-$repo/build/src/eyelevel/tools/eyelevel}")
data=$repo/../shared/data
mkdir -p "$out"

look() {  # look NAME INPUT SHIFT_M
  local name=$1 input=$2 shift_m=$3
  if [[ -f "$out/${name}_sheet.png" ]]; then
    echo "$name: kept $out/${name}_sheet.png"
    return
  fi
  "$eyelevel" -q adapt "$input" --shift-m "$shift_m" -o "$out/${name}_adapted.jpg" \
    --inspect-out "$out/${name}_sheet.png" --perspective 0,0,90,640x480 \
    --perspective 180,0,90,640x480
  echo "$name: $out/${name}_sheet.png"
}

for f in "$data"/real/*.jpg "$data"/real/*.hdr "$data"/real-depth/*_rgb.*; do
  [[ -f "$f" ]] || continue
  name=$(basename "${f%.*}")
  look "${name%_rgb}" "$f" 0.25
done
for f in "$data"/real-pairs/*_top.png; do
  [[ -f "$f" ]] || continue
  name=$(basename "${f%_top.png}")
  look "$name" "$f" -0.20
done
