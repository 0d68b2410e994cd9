#!/usr/bin/env bash
# Scores a depth-network weight file on the two photoreal panoramas with true depth of
# shared/data/real-depth (validation only; see its SOURCES.md): estimates the depth of each with
# `eyelevel estimate --weights WEIGHTS` (the network's own metric scale, no floor-fit scaling),
# scores it with `eyelevel compare --depth` against the reference, raw and median-aligned
# (A x median(B) / median(A); every pixel weighs the same), and prints a Markdown table.
#   mp3d     metric reference (float EXR, metres); its one invalid pixel (1e10) is left out with
#            --max-depth 1000.
#   realsee  relative reference (uint16 PNG, unknown units): only the median-aligned row is
#            meaningful, its RMSE is in the file's units; the raw row is marked not meaningful.
# OUT_DIR (default: a new temporary folder) receives NAME_est.exr, NAME.json, NAME.txt (the
# compare outputs) and report.md (the table printed).
# Usage: scripts/real-depth-report.sh WEIGHTS [OUT_DIR]   (about 30 s on 2 cores)
# Environment: EYELEVEL (default build/src/eyelevel/tools/eyelevel), REAL_DEPTH_DATA (default
# ../shared/data/real-depth beside the repository).
set -euo pipefail
weights=${1:?usage: $0 WEIGHTS [OUT_DIR]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=${EYELEVEL:-$repo/build/src/eyelevel/tools/eyelevel}
data=${REAL_DEPTH_DATA:-$repo/../shared/data/real-depth}
out=${2:-$(mktemp -d "${TMPDIR:-/tmp}/real-depth-report.XXXXXX")}
[[ -f "$weights" ]] || { echo "$0: $weights: weight file does not exist" >&2; exit 1; }
[[ -x "$eyelevel" ]] || { echo "$0: $eyelevel: eyelevel binary not found (build it, or set EYELEVEL)" >&2; exit 1; }
mkdir -p "$out"

score() {  # score NAME PANORAMA REFERENCE [COMPARE OPTIONS...]
  local name=$1 pano=$data/$2 reference=$data/$3
  "$eyelevel" -q estimate "$pano" --weights "$weights" -o "$out/${name}_est.exr"
  "$eyelevel" compare --depth "$out/${name}_est.exr" "$reference" "${@:4}" >"$out/$name.txt"
  "$eyelevel" compare --depth "$out/${name}_est.exr" "$reference" "${@:4}" --json >"$out/$name.json"
}
score mp3d mp3d_render_rgb.png mp3d_render_depth.exr --max-depth 1000
score realsee realsee_render_rgb.jpg realsee_render_depth_relative.png --units-b relative

python3 - "$weights" "$out" mp3d realsee <<'EOF' | tee "$out/report.md"
import json, sys

weights, out, names = sys.argv[1], sys.argv[2], sys.argv[3:]
print(f"Depth network `{weights}` on shared/data/real-depth (network scale; median alignment: "
      "A x median(B) / median(A); plain per-pixel means)\n")
print("| panorama | reference | row | scale | AbsRel | RMSE | RMSE log | δ<1.25 | δ<1.25² "
      "| δ<1.25³ | pixels |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    with open(f"{out}/{name}.json") as f:
        r = json.load(f)
    relative = r["rmse_units"] == "relative"
    reference = "relative units" if relative else "metric (m)"
    rmse_unit = "" if relative else " m"
    for row, label, scale in (("raw", "raw", 1.0), ("aligned", "median-aligned", r["scale"])):
        m = r[row]
        if row == "raw" and not r["raw_meaningful"]:
            label = "raw (not meaningful)"
        print(f"| {name} | {reference} | {label} | {scale:.4g} | {m['abs_rel']:.3f} "
              f"| {m['rmse']:.4g}{rmse_unit} | {m['rmse_log']:.3f} | {100 * m['delta1']:.1f}% "
              f"| {100 * m['delta2']:.1f}% | {100 * m['delta3']:.1f}% | {r['pixels']} |")
EOF
echo "(files in $out)" >&2
